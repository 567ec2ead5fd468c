#pragma once
// For the fuzz targets that start from JSON: the input parsed, or nullopt when it is not JSON
// (the JSON library's own parser is not what these targets test).
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>

inline std::optional<nlohmann::json> fuzz_json(const std::uint8_t* data, std::size_t size) {
  try {
    return nlohmann::json::parse(reinterpret_cast<const char*>(data), reinterpret_cast<const char*>(data) + size);
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

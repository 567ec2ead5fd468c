// libFuzzer target: hand parameter JSON (`--params` / `--pose` files): the JSON parse, the
// flattening of nested arrays and the checks of every value, on the open hand.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "oakink/core/errors.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/params_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const oakink::hand::HandModel model = oakink::hand::open_hand();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(reinterpret_cast<const char*>(data), reinterpret_cast<const char*>(data) + size);
  } catch (const nlohmann::json::exception&) {
    return 0;
  }
  try {
    if (j.is_array()) {
      for (std::size_t i = 0; i < j.size() && i < 64; ++i) (void)oakink::hand::parse_hand_params(model, j[i], i);
    } else {
      (void)oakink::hand::parse_hand_params(model, j, 0);
    }
  } catch (const oakink::Error&) {
  }
  return 0;
}

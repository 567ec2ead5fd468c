#pragma once
// Byte-level fixtures for the npy / zip and gen tests: .npy files and stored ZIP archives written here, so
// the readers are tested against bytes whose every field the test chose; and a python3 that
// imports numpy (and torch) for fixtures written by the real libraries.
#include <array>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "testing/testing.hpp"

namespace oakink::test {

using Bytes = std::vector<std::uint8_t>;

inline void append(Bytes& b, const std::string& s) { b.insert(b.end(), s.begin(), s.end()); }
inline void put_le(Bytes& b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(std::uint8_t(v >> (8 * i)));
}
template <typename T>
void append_values(Bytes& b, const std::vector<T>& values) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(values.data());
  b.insert(b.end(), p, p + values.size() * sizeof(T));
}

// A version 1.0 .npy file with this header dict (padded as numpy pads it) and raw data.
inline Bytes npy(const std::string& header_dict, const Bytes& data, int version = 1) {
  Bytes b = {0x93, 'N', 'U', 'M', 'P', 'Y', std::uint8_t(version), 0};
  std::string h = header_dict;
  const std::size_t prefix = version == 1 ? 10 : 12;
  while ((prefix + h.size() + 1) % 64) h += ' ';
  h += '\n';
  put_le(b, h.size(), version == 1 ? 2 : 4);
  append(b, h);
  b.insert(b.end(), data.begin(), data.end());
  return b;
}
inline std::string header(const std::string& descr, const std::string& shape, bool fortran = false) {
  return "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") + ", 'shape': " + shape + ", }";
}

inline std::uint32_t crc32(const Bytes& b) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t x : b) {
    c ^= x;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

// A ZIP archive of stored (uncompressed) members, in the given order.
inline Bytes zip_stored(const std::vector<std::pair<std::string, Bytes>>& members) {
  Bytes out, central;
  for (const auto& [name, data] : members) {
    const std::uint64_t offset = out.size();
    const std::uint32_t crc = crc32(data);
    put_le(out, 0x04034b50, 4);
    put_le(out, 20, 2), put_le(out, 0, 2), put_le(out, 0, 2), put_le(out, 0, 2), put_le(out, 0, 2);
    put_le(out, crc, 4), put_le(out, data.size(), 4), put_le(out, data.size(), 4);
    put_le(out, name.size(), 2), put_le(out, 0, 2);
    append(out, name);
    out.insert(out.end(), data.begin(), data.end());
    put_le(central, 0x02014b50, 4);
    put_le(central, 20, 2), put_le(central, 20, 2), put_le(central, 0, 2), put_le(central, 0, 2);
    put_le(central, 0, 2), put_le(central, 0, 2);
    put_le(central, crc, 4), put_le(central, data.size(), 4), put_le(central, data.size(), 4);
    put_le(central, name.size(), 2), put_le(central, 0, 2), put_le(central, 0, 2);
    put_le(central, 0, 2), put_le(central, 0, 2), put_le(central, 0, 4), put_le(central, offset, 4);
    append(central, name);
  }
  const std::uint64_t cd_offset = out.size();
  out.insert(out.end(), central.begin(), central.end());
  put_le(out, 0x06054b50, 4);
  put_le(out, 0, 2), put_le(out, 0, 2), put_le(out, members.size(), 2), put_le(out, members.size(), 2);
  put_le(out, central.size(), 4), put_le(out, cd_offset, 4), put_le(out, 0, 2);
  return out;
}

inline void write_file(const std::string& path, const Bytes& b) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

using oakink::testing::find_python;

}  // namespace oakink::test

#pragma once
// md5 (RFC 1321) of a byte string, for ids and splits that must match Python's hashlib:
// OakInk-Shape's split (int(md5(id).hexdigest(), 16) % 10), grasp ids, dataset digests.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace oakink {

std::array<std::uint8_t, 16> md5(std::string_view data);
// 32 lowercase hex digits.
std::string md5_hex(std::string_view data);
// The digest read as a big-endian 128-bit integer (Python's int(hexdigest, 16)), mod m.
// \pre m >= 1
int md5_mod(std::string_view data, int m);

}  // namespace oakink

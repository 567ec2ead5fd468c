// libFuzzer target: the .npy reader and, through the zip reader, .npz archives (a user's
// bps.npz). The first byte picks which.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/core/zip.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  try {
    if (data[0] & 1) {
      (void)oakink::parse_npy(std::span<const std::uint8_t>(data + 1, size - 1), "fuzz.npy");
    } else {
      const oakink::ZipArchive zip(std::vector<std::uint8_t>(data + 1, data + size), "fuzz.npz");
      for (const auto& e : zip.entries()) {
        const std::vector<std::uint8_t> member = zip.read(e);
        (void)oakink::parse_npy(member, e.name);
      }
    }
  } catch (const oakink::Error&) {
  }
  return 0;
}

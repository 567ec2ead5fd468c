// libFuzzer target: the .oakhand model format.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/hand/model_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)oakink::hand::oakhand_from_bytes(std::vector<std::uint8_t>(data, data + size), "fuzz.oakhand");
  } catch (const oakink::Error&) {
  }
  return 0;
}

// libFuzzer target: the PLY reader (ASCII and binary, both endiannesses, labels and colours).
#include <cstddef>
#include <cstdint>
#include <string>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    oakink::geom::ReadOptions o;
    o.read_normals = true;
    (void)oakink::geom::parse_ply(bytes, "fuzz.ply", o);
  } catch (const oakink::Error&) {
  }
  return 0;
}

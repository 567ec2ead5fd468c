// libFuzzer target: the OBJ reader (welded and not).
#include <cstddef>
#include <cstdint>
#include <string>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (bool weld : {false, true}) {
    try {
      oakink::geom::ReadOptions o;
      o.weld = weld;
      (void)oakink::geom::parse_obj(text, "fuzz.obj", o);
    } catch (const oakink::Error&) {
    }
  }
  return 0;
}

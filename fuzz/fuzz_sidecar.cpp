// libFuzzer target: the JSON sidecar of `oakink oak add` (parts, phrases, scale, category)
// applied to a small labelled mesh, as the importers and the Python binding's add_object do.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "fuzz_json.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/oak/phrases.hpp"
#include "oakink/repo/importers.hpp"

namespace {

oakink::geom::Mesh box() {
  oakink::geom::Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << 0.05 * (i & 1), 0.05 * ((i >> 1) & 1), 0.05 * ((i >> 2) & 1);
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  m.labels = {0, 0, 0, 0, 1, 1, 1, 1};
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const oakink::oak::Vocabulary vocabulary = oakink::oak::Vocabulary::builtin();
  const auto parsed = fuzz_json(data, size);
  if (!parsed) return 0;
  const nlohmann::json& j = *parsed;
  try {
    (void)oakink::repo::make_user_object(box(), j, "fuzz.json", "fuzz.ply", "fuzz", vocabulary);
  } catch (const oakink::Error&) {
  }
  return 0;
}

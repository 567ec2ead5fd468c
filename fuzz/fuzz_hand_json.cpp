// libFuzzer target: hand parameter JSON (`--params` / `--pose` files): the JSON parse, the
// flattening of nested arrays and the checks of every value, on the open hand.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "fuzz_json.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/params_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const oakink::hand::HandModel model = oakink::hand::open_hand();
  const auto parsed = fuzz_json(data, size);
  if (!parsed) return 0;
  const nlohmann::json& j = *parsed;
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

// libFuzzer target: the pickle reader (MANO files, hand_param.pkl) and what is built from a
// parsed document (a MANO model, hand parameters). Every input must end in a parsed value or
// an oakink::Error; a crash, a leak or undefined behaviour is a finding.
#include <cstddef>
#include <cstdint>
#include <span>

#include "oakink/core/errors.hpp"
#include "oakink/hand/model_io.hpp"
#include "oakink/hand/pickle.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace oakink::hand;
  try {
    const pickle::Document doc = pickle::parse(std::span<const std::uint8_t>(data, size), "fuzz");
    (void)doc.root().describe();
    try {
      (void)mano_from_pickle(doc);
    } catch (const oakink::Error&) {
    }
    try {
      (void)hand_params_from_pickle(doc);
    } catch (const oakink::Error&) {
    }
  } catch (const oakink::Error&) {
  }
  return 0;
}

#include "oakink/core/errors.hpp"

namespace oakink {

void require(bool cond, const std::string& message) {
  if (!cond) throw InvalidInputError(message);
}

}  // namespace oakink

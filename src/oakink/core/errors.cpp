#include "oakink/core/errors.hpp"

namespace oakink {

void require(bool cond, const std::string& message) {
  if (!cond) throw InvalidInputError(message);
}

void rethrow_in(const std::string& context) {
  try {
    throw;
  } catch (const ConsistencyError& e) {
    throw ConsistencyError(context + ": " + e.what());
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(context + ": " + e.what());
  } catch (const IOError& e) {
    throw IOError(context + ": " + e.what());
  } catch (const SecurityError& e) {
    throw SecurityError(context + ": " + e.what());
  } catch (const Error& e) {
    throw Error(context + ": " + e.what());
  }
}

}  // namespace oakink

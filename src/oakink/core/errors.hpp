#pragma once
// The few typed exceptions of the library. The command line catches oakink::Error and
// prints what() as one sentence with a non-zero exit code.
#include <stdexcept>
#include <string>

namespace oakink {

// Base of every error the library throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad arguments or data that violate a documented precondition (\pre).
class InvalidInputError : public Error {
 public:
  using Error::Error;
};

// A file that cannot be read, written or parsed. Message names the file, line/element.
class IOError : public Error {
 public:
  using Error::Error;
};

// A file whose content is understood but not allowed (e.g. a pickle naming a
// forbidden global).
class SecurityError : public Error {
 public:
  using Error::Error;
};

// Store / repository consistency errors (duplicate id, unknown phrase, schema version).
class ConsistencyError : public Error {
 public:
  using Error::Error;
};

// Throws InvalidInputError(message) when cond is false.
void require(bool cond, const std::string& message);
// Inside a catch block: re-throws the oakink error being handled with `context` in front,
// keeping its type ("file 3 of 5 ('a.ply'): ...").
[[noreturn]] void rethrow_in(const std::string& context);

}  // namespace oakink

#pragma once
// Errors and invariant checks shared by every module.
//
// Public functions validate their inputs and throw dsrl::InvalidArgument with a message that names
// the offending argument or field; internal invariants use DSRL_ASSERT, which stays on in release
// builds because the checks are cheap and a silent wrong answer is worse than an abort.

#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace dsrl {

/// Base of every error dsrl throws on purpose. The message is one line a user can act on.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A caller passed a value that violates a documented precondition.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

/// Text (a task file, a formula, a checkpoint) could not be read. line/column are 1-based, 0 if unknown.
class ParseError : public Error {
 public:
  ParseError(const std::string& message, int line = 0, int column = 0)
      : Error(message), line_(line), column_(column) {}
  int line() const { return line_; }
  int column() const { return column_; }

 private:
  int line_;
  int column_;
};

/// Throws InvalidArgument(message) unless condition holds.
inline void require(bool condition, const char* message) {
  if (!condition) throw InvalidArgument(message);
}
inline void require(bool condition, const std::string& message) {
  if (!condition) throw InvalidArgument(message);
}
/// Throws InvalidArgument(fmt::format(format, args...)) unless condition holds. The message is
/// built only on failure, so checks in hot paths (a plant or environment step) do not allocate.
template <typename... Args>
  requires(sizeof...(Args) > 0)
void require(bool condition, fmt::format_string<Args...> format, Args&&... args) {
  if (!condition) throw InvalidArgument(fmt::format(format, std::forward<Args>(args)...));
}

[[noreturn]] void assertion_failed(const char* expression, const char* file, int line);

}  // namespace dsrl

#define DSRL_ASSERT(expression) \
  ((expression) ? static_cast<void>(0) : ::dsrl::assertion_failed(#expression, __FILE__, __LINE__))

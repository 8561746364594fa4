// Status: the result of an operation that can fail on bad input or I/O, with a human message.
#pragma once

#include <string>
#include <utility>

namespace pivot::logs {

// Either ok or an error carrying a message that names what was wrong (and, for file content, the
// byte offset). Copyable and movable.
class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status ok() { return {}; }
  static Status error(std::string message) { return Status(std::move(message)); }

  [[nodiscard]] bool is_ok() const { return !failed_; }
  [[nodiscard]] const std::string& message() const { return message_; }

  // Prefixes context to an error ("reading chunk: " + message); ok stays ok.
  [[nodiscard]] Status with_context(const std::string& context) const {
    return failed_ ? Status(context + ": " + message_) : Status();
  }

 private:
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}
  bool failed_ = false;
  std::string message_;
};

}  // namespace pivot::logs

// Returns early from the calling function when `expr` yields an error Status.
#define PIVOT_RETURN_IF_ERROR(expr)                   \
  do {                                                \
    ::pivot::logs::Status pivot_status_ = (expr);     \
    if (!pivot_status_.is_ok()) return pivot_status_; \
  } while (0)

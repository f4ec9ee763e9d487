#include "core/util/check.h"

namespace plantnerf {

namespace {
std::string FormatUserError(const std::string& where, const std::string& problem,
                            const std::string& value, const std::string& expected) {
  std::string msg = where.empty() ? problem : where + ": " + problem;
  if (!value.empty() && !expected.empty()) {
    msg += fmt::format(" (got {}, expected {})", value, expected);
  } else if (!value.empty()) {
    msg += fmt::format(" (got {})", value);
  } else if (!expected.empty()) {
    msg += fmt::format(" (expected {})", expected);
  }
  return msg;
}
}  // namespace

UserError::UserError(std::string where, std::string problem, std::string value,
                     std::string expected)
    : std::runtime_error(FormatUserError(where, problem, value, expected)),
      where_(std::move(where)) {}

bool FailValidation(std::string* error, std::string message) {
  if (error) *error = std::move(message);
  return false;
}

bool FailValidation(std::string* error, const std::string& field, const std::string& why,
                    const std::string& value) {
  return FailValidation(error, value.empty() ? fmt::format("{}: {}", field, why)
                                             : fmt::format("{}: {} (got {})", field, why, value));
}

namespace internal {
void ThrowCheckFailure(const char* file, int line, const char* expr, const std::string& message) {
  std::string msg = fmt::format("{}:{}: Check failed: {}", file, line, expr);
  if (!message.empty()) msg += " " + message;
  throw InvariantError(msg);
}
}  // namespace internal

}  // namespace plantnerf

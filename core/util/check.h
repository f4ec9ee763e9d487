// Errors in three tiers (after COLMAP THROW_CHECK and Ceres IsValid):
//  1. InvariantError: a programming error; thrown by THROW_CHECK with file:line so the GUI survives.
//  2. UserError: bad user input; names the file (or option), the offending value and what was
//     expected. The CLI prints it and exits with kExitUserError.
//  3. Run outcomes (converged, stopped, diverged) are not errors; they go into each stage's Summary.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace plantnerf {

// Process exit codes shared by every CLI subcommand.
enum ExitCode : int {
  kExitOk = 0,
  kExitUserError = 1,    // bad input: a file, an option or a value; the message says which
  kExitUsage = 2,        // wrong command-line syntax (CLI11 reports it)
  kExitInternalError = 3,  // an invariant failed: a bug
  kExitInterrupted = 130,  // stopped by SIGINT; the project is left resumable
};

// A failed internal invariant: a bug, not bad input.
class InvariantError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// Bad user input. `what()` reads "<where>: <problem> (got <value>, expected <expected>)".
class UserError : public std::runtime_error {
 public:
  // `where` is a file path, an option name or "<file>:<key>"; `problem` says what is wrong.
  UserError(std::string where, std::string problem, std::string value = "",
            std::string expected = "");
  // The file, option or key the problem is in.
  const std::string& where() const { return where_; }

 private:
  std::string where_;
};

// Writes `message` to `error` (when not null) and returns false: the tail of every IsValid.
bool FailValidation(std::string* error, std::string message);

// The same with the message "<field>: <why> (got <value>)" (the value is left out when empty).
bool FailValidation(std::string* error, const std::string& field, const std::string& why,
                    const std::string& value);

namespace internal {
[[noreturn]] void ThrowCheckFailure(const char* file, int line, const char* expr,
                                    const std::string& message);
}  // namespace internal

}  // namespace plantnerf

// Throws InvariantError("file:line: Check failed: expr <message>") when `cond` is false.
#define THROW_CHECK(cond)                                                           \
  do {                                                                              \
    if (!(cond)) ::plantnerf::internal::ThrowCheckFailure(__FILE__, __LINE__, #cond, ""); \
  } while (0)

// As THROW_CHECK, with a fmt-formatted message appended.
#define THROW_CHECK_MSG(cond, ...)                                                  \
  do {                                                                              \
    if (!(cond))                                                                    \
      ::plantnerf::internal::ThrowCheckFailure(__FILE__, __LINE__, #cond,           \
                                               fmt::format(__VA_ARGS__));           \
  } while (0)

#define PLANTNERF_CHECK_OP_(a, op, b)                                                \
  do {                                                                              \
    const auto& pn_a_ = (a);                                                        \
    const auto& pn_b_ = (b);                                                        \
    if (!(pn_a_ op pn_b_))                                                          \
      ::plantnerf::internal::ThrowCheckFailure(__FILE__, __LINE__, #a " " #op " " #b, \
                                               fmt::format("({} vs {})", pn_a_, pn_b_)); \
  } while (0)

// Comparison checks that print both operands on failure.
#define THROW_CHECK_EQ(a, b) PLANTNERF_CHECK_OP_(a, ==, b)
#define THROW_CHECK_NE(a, b) PLANTNERF_CHECK_OP_(a, !=, b)
#define THROW_CHECK_LT(a, b) PLANTNERF_CHECK_OP_(a, <, b)
#define THROW_CHECK_LE(a, b) PLANTNERF_CHECK_OP_(a, <=, b)
#define THROW_CHECK_GT(a, b) PLANTNERF_CHECK_OP_(a, >, b)
#define THROW_CHECK_GE(a, b) PLANTNERF_CHECK_OP_(a, >=, b)

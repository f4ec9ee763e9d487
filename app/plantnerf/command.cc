#include "app/plantnerf/command.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace plantnerf::cli {
namespace {
std::vector<CommandSpec>& Registry() {
  static std::vector<CommandSpec> registry;
  return registry;
}
}  // namespace

std::vector<CommandSpec> RegisteredCommands() {
  std::vector<CommandSpec> commands = Registry();
  std::sort(commands.begin(), commands.end(),
            [](const CommandSpec& a, const CommandSpec& b) { return a.name < b.name; });
  return commands;
}

bool RegisterCommand(CommandSpec spec) {
  Registry().push_back(std::move(spec));
  return true;
}

void PrintSummary(const GlobalFlags& flags, const Json& summary, const std::string& text) {
  if (flags.json) {
    std::cout << summary.dump(2) << std::endl;
  } else {
    std::cout << text;
    if (!text.empty() && text.back() != '\n') std::cout << '\n';
    std::cout.flush();
  }
}

CLI::Validator IntegerIn(int64_t lo, int64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        errno = 0;
        char* end = nullptr;
        const long long v = std::strtoll(text.c_str(), &end, 10);
        const bool parsed = !text.empty() && end != nullptr && *end == '\0' && errno == 0;
        if (parsed && v >= lo && v <= hi) return "";
        return fmt::format("{} is {} (expected an integer from {} to {})", text,
                           parsed ? "out of range" : "not an integer", lo, hi);
      },
      fmt::format("in [{}, {}]", lo, hi));
}

CLI::Validator NumberIn(double lo, double hi, bool above_lo) {
  return CLI::Validator(
      [lo, hi, above_lo](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool parsed = !text.empty() && end != nullptr && *end == '\0';
        const bool in = std::isfinite(v) && (above_lo ? v > lo : v >= lo) && v <= hi;
        if (parsed && in) return "";
        return fmt::format("{} is {} (expected a number {} {:g} and ≤ {:g})", text,
                           parsed ? "out of range" : "not a number", above_lo ? ">" : "≥", lo, hi);
      },
      fmt::format("in {}{:g}, {:g}]", above_lo ? "(" : "[", lo, hi));
}

CLI::Validator OneOf(std::vector<std::string> choices) {
  const std::string list = fmt::format("{}", fmt::join(choices, ", "));
  return CLI::Validator(
      [choices, list](std::string& text) -> std::string {
        if (std::find(choices.begin(), choices.end(), text) != choices.end()) return "";
        return fmt::format("\"{}\" is not one of {}", text, list);
      },
      "one of " + list);
}

}  // namespace plantnerf::cli

#include "app/plantnerf/command.h"

#include <algorithm>
#include <iostream>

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

}  // namespace plantnerf::cli

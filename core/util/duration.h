// Durations as users type them on the command line and in manifests.
#pragma once

#include <string>

namespace plantnerf {

// Parses a duration: "90" or "90s" (seconds), "10m", "1.5h". Throws UserError naming `option`
// for anything else or a negative value.
double ParseDuration(const std::string& text, const std::string& option);

}  // namespace plantnerf

#include "core/util/duration.h"

#include <cmath>

#include "core/util/check.h"

namespace plantnerf {

double ParseDuration(const std::string& text, const std::string& option) {
  double factor = 1.0;
  std::string number = text;
  if (!number.empty()) {
    const char unit = number.back();
    if (unit == 's' || unit == 'm' || unit == 'h') {
      factor = unit == 's' ? 1.0 : unit == 'm' ? 60.0 : 3600.0;
      number.pop_back();
    }
  }
  size_t used = 0;
  double value = -1;
  try {
    value = std::stod(number, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (number.empty() || used != number.size() || !std::isfinite(value) || value < 0) {
    throw UserError(option, "not a duration", text, "seconds, or a number with s, m or h (10m)");
  }
  return value * factor;
}

}  // namespace plantnerf

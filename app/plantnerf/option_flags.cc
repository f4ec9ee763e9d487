#include "app/plantnerf/option_flags.h"

#include <cmath>

namespace plantnerf::cli {

Json ParseFlagValue(const std::string& flag, const std::string& type, const std::string& text) {
  auto bad = [&](const std::string& expected) {
    return CLI::ValidationError(flag, "\"" + text + "\" is not " + expected);
  };
  auto number = [&](const std::string& t) -> Json {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (t.empty() || used != t.size() || !std::isfinite(v)) throw bad("a finite number");
    return v;
  };
  if (type == OptionValue<int64_t>::kExpected) {
    size_t used = 0;
    long long v = 0;
    try {
      v = std::stoll(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (text.empty() || used != text.size()) throw bad("an integer");
    return static_cast<int64_t>(v);
  }
  if (type == OptionValue<double>::kExpected) return number(text);
  if (type == OptionValue<std::array<double, 3>>::kExpected) {
    Json out = Json::array();
    size_t start = 0;
    while (start <= text.size()) {
      const size_t comma = std::min(text.find(',', start), text.size());
      out.push_back(number(text.substr(start, comma - start)));
      start = comma + 1;
    }
    return out;
  }
  return text;  // strings and paths
}

}  // namespace plantnerf::cli

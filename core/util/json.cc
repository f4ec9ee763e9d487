#include "core/util/json.h"

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "core/util/file.h"
#include "core/util/json_parse.h"

namespace plantnerf {
namespace {

// The offending number of nlohmann's "number overflow parsing '1e999'" message, else the message.
std::string NumberAround(const std::string& what) {
  const size_t open = what.find('\'');
  const size_t close = open == std::string::npos ? open : what.find('\'', open + 1);
  if (close != std::string::npos) return what.substr(open + 1, close - open - 1);
  return what;
}

// Parses JSON text read from `context`; every nlohmann error becomes a UserError naming it.
Json ParseJsonText(const std::string& text, const std::string& context) {
  try {
    return ParseJsonRefusingDuplicateKeys(text, context, /*allow_exceptions=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    throw UserError(context, fmt::format("invalid JSON at byte {}", e.byte), "",
                    "a well-formed JSON document");
  } catch (const nlohmann::json::out_of_range& e) {
    throw UserError(context, "a number is out of range", NumberAround(e.what()),
                    "numbers within ±1.8e308");
  } catch (const nlohmann::json::exception& e) {
    throw UserError(context, "invalid JSON", e.what(), "a well-formed JSON document");
  }
}

}  // namespace

Json ParseJsonRefusingDuplicateKeys(const std::string& text, const std::string& context,
                                    bool allow_exceptions) {
  std::vector<std::set<std::string>> keys;  // the keys of each open object
  const Json::parser_callback_t no_duplicates = [&](int, Json::parse_event_t event, Json& parsed) {
    if (event == Json::parse_event_t::object_start) {
      keys.emplace_back();
    } else if (event == Json::parse_event_t::object_end) {
      if (!keys.empty()) keys.pop_back();
    } else if (event == Json::parse_event_t::key && !keys.empty()) {
      const std::string key = parsed.get<std::string>();
      if (!keys.back().insert(key).second) {
        throw UserError(context, "duplicate key \"" + key + "\" (the last one would win silently)",
                        "", "each key once per object");
      }
    }
    return true;
  };
  return Json::parse(text, no_duplicates, allow_exceptions);
}

Json ReadJsonFile(const std::filesystem::path& path) {
  const std::string text = ReadFileToString(path);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw UserError(path.string(), "file is empty", "", "a JSON document");
  }
  return ParseJsonText(text, path.string());
}

void WriteJsonFile(const std::filesystem::path& path, const Json& j, int indent) {
  std::string text = j.dump(indent);
  text += '\n';
  WriteFileAtomic(path, text);
}

std::string DescribeJson(const Json& j) {
  switch (j.type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::boolean: return j.get<bool>() ? "true" : "false";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float: return "number " + j.dump();
    case Json::value_t::string: {
      std::string s = j.get<std::string>();
      if (s.size() > 40) s = s.substr(0, 37) + "...";
      return "string \"" + s + "\"";
    }
    case Json::value_t::array: return fmt::format("array of {}", j.size());
    case Json::value_t::object: return fmt::format("object with {} keys", j.size());
    default: return "binary";
  }
}

double JsonGetFinite(const Json& j, const std::string& key, const std::string& context) {
  const double v = JsonGet<double>(j, key, context, "a finite number");
  if (!std::isfinite(v)) {
    throw UserError(context, "key \"" + key + "\" is not finite", DescribeJson(j.at(key)),
                    "a finite number");
  }
  return v;
}

}  // namespace plantnerf

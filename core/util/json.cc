#include "core/util/json.h"

#include <cmath>

#include "core/util/file.h"

namespace plantnerf {

Json ReadJsonFile(const std::filesystem::path& path) {
  const std::string text = ReadFileToString(path);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw UserError(path.string(), "file is empty", "", "a JSON document");
  }
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw UserError(path.string(), fmt::format("invalid JSON at byte {}", e.byte), "",
                    "a well-formed JSON document");
  }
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

// JSON helpers over nlohmann-json with errors that name the file, the key, the value found and
// what was expected.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

#include "core/util/check.h"

namespace plantnerf {

using Json = nlohmann::json;

// Parses a JSON file. Throws UserError naming the file (and the parse position) on failure.
Json ReadJsonFile(const std::filesystem::path& path);

// Writes `j` atomically, pretty-printed with `indent` spaces (-1: compact).
void WriteJsonFile(const std::filesystem::path& path, const Json& j, int indent = 2);

// Short human description of a JSON value's type and content, for error messages
// ("number 3.5", "string \"abc\"", "null", "array of 3").
std::string DescribeJson(const Json& j);

// Reads `j[key]` as T. `context` names where `j` came from ("fox/transforms.json: frames[3]").
// Throws UserError when the key is missing or has the wrong type; `expected` says what it should
// be (e.g. "a number", "a 4x4 array").
template <typename T>
T JsonGet(const Json& j, const std::string& key, const std::string& context,
          const std::string& expected) {
  if (!j.is_object()) {
    throw UserError(context, "not a JSON object", DescribeJson(j), "an object");
  }
  const auto it = j.find(key);
  if (it == j.end()) {
    throw UserError(context, "missing key \"" + key + "\"", "", expected);
  }
  try {
    return it->template get<T>();
  } catch (const nlohmann::json::exception&) {
    throw UserError(context, "key \"" + key + "\" has the wrong type", DescribeJson(*it), expected);
  }
}

// As JsonGet, but returns `fallback` when the key is absent (a present key of the wrong type
// is still an error).
template <typename T>
T JsonGetOr(const Json& j, const std::string& key, const T& fallback, const std::string& context,
            const std::string& expected) {
  if (!j.is_object() || !j.contains(key) || j.at(key).is_null()) return fallback;
  return JsonGet<T>(j, key, context, expected);
}

// Reads a finite number from j[key]; rejects NaN/Inf and non-numbers with a UserError.
double JsonGetFinite(const Json& j, const std::string& key, const std::string& context);

}  // namespace plantnerf

#include "core/io/json_values.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "core/util/file.h"
#include "core/util/json_parse.h"

namespace plantnerf {

namespace {

// Replaces bare NaN / Infinity tokens outside strings by quoted strings.
std::string QuoteNonFiniteTokens(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 16);
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      out += c;
      continue;
    }
    auto starts = [&](const char* token) { return text.compare(i, std::strlen(token), token) == 0; };
    if (starts("-Infinity")) {
      out += "\"-Infinity\"";
      i += 8;
    } else if (starts("Infinity")) {
      out += "\"Infinity\"";
      i += 7;
    } else if (starts("-NaN")) {
      out += "\"NaN\"";
      i += 3;
    } else if (starts("NaN")) {
      out += "\"NaN\"";
      i += 2;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

Json ReadJsonFileLenient(const std::filesystem::path& path) {
  RequireFile(path, "JSON file");
  const std::string text = ReadFileToString(path);
  Json j = ParseJsonRefusingDuplicateKeys(text, path.string(), false);
  if (!j.is_discarded()) return j;
  j = ParseJsonRefusingDuplicateKeys(QuoteNonFiniteTokens(text), path.string(), false);
  if (!j.is_discarded()) return j;
  return ReadJsonFile(path);  // throws the standard error with the parse position
}

double JsonFiniteNumber(const Json& value, const std::string& context) {
  if (value.is_number()) {
    const double v = value.get<double>();
    if (!std::isfinite(v)) throw UserError(context, "is not finite", value.dump(), "a finite number");
    return v;
  }
  if (value.is_string()) {
    const std::string s = value.get<std::string>();
    if (s == "NaN" || s == "Infinity" || s == "-Infinity") {
      throw UserError(context, "is " + s, "", "a finite number");
    }
  }
  throw UserError(context, "is not a number", DescribeJson(value), "a finite number");
}

Eigen::MatrixXd JsonMatrix(const Json& value, int rows, int cols, const std::string& context,
                           int allow_rows) {
  const std::string shape = fmt::format("a {}x{} array of numbers", rows, cols);
  if (!value.is_array()) throw UserError(context, "is not a matrix", DescribeJson(value), shape);
  const int n = static_cast<int>(value.size());
  if (n != rows && !(allow_rows > 0 && n == allow_rows)) {
    throw UserError(context, "has the wrong number of rows", std::to_string(n), shape);
  }
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(rows, cols);
  for (int r = 0; r < n; ++r) {
    const Json& row = value[r];
    const std::string row_ctx = fmt::format("{}[{}]", context, r);
    if (!row.is_array() || static_cast<int>(row.size()) != cols) {
      throw UserError(row_ctx, "has the wrong number of columns", DescribeJson(row),
                      fmt::format("an array of {} numbers", cols));
    }
    for (int c = 0; c < cols; ++c) {
      m(r, c) = JsonFiniteNumber(row[c], fmt::format("{}[{}]", row_ctx, c));
    }
  }
  return m;
}

int JsonPositiveInt(const Json& value, const std::string& context) {
  const double v = JsonFiniteNumber(value, context);
  if (v != std::floor(v) || v <= 0 || v > (1 << 30)) {
    throw UserError(context, "must be a positive integer", value.dump(), "a positive integer");
  }
  return static_cast<int>(v);
}

}  // namespace plantnerf

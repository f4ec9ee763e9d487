// Helpers for reading numbers, matrices and JSON files that some tools write with bare NaN /
// Infinity (Python's json module does). Shared by the transforms.json and ROMI readers.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>

#include "core/util/json.h"

namespace plantnerf {

// Parses a JSON file. Bare NaN, Infinity and -Infinity tokens outside strings are accepted and
// become the strings "NaN", "Infinity", "-Infinity", so that the readers can report "… is NaN"
// at the exact key instead of a parse error. Any other syntax error throws UserError naming the
// file, the line and the column.
Json ReadJsonFileLenient(const std::filesystem::path& path);

// A finite number at `value`; `context` names it ("f.json: frames[2].transform_matrix[0][1]").
// Throws UserError for NaN/Inf, strings, null or other types.
double JsonFiniteNumber(const Json& value, const std::string& context);

// A rows × cols matrix from a JSON array of row arrays; throws UserError naming `context`
// for wrong shapes or non-finite entries. `allow_rows` (if > 0) also accepts that many rows
// (e.g. a 3×4 transform_matrix for a 4×4 one); the missing rows are left as identity.
Eigen::MatrixXd JsonMatrix(const Json& value, int rows, int cols, const std::string& context,
                           int allow_rows = 0);

// A positive integer (as a JSON integer, or a float with an integer value such as 1080.0).
int JsonPositiveInt(const Json& value, const std::string& context);

}  // namespace plantnerf

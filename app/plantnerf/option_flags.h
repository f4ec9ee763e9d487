// Command-line flags made from an options table (core/util/options.h): every field that declares
// a flag becomes one, with the field's help and rule in --help, its value parsed by the field's
// type and checked by its rule when the command line is read (so a bad value names the flag and
// says what was expected), and stored under the field's JSON key.
#pragma once

#include <CLI/CLI.hpp>

#include <set>
#include <string>

#include "core/util/json.h"
#include "core/util/options.h"

namespace plantnerf::cli {

// The JSON value of flag text `text` for a field whose JSON type is `type` ("an integer", "a
// finite number", "a string", "an array of numbers", …). Throws CLI::ValidationError naming
// `flag` when the text is not such a value.
Json ParseFlagValue(const std::string& flag, const std::string& type, const std::string& text);

// Adds the flags of `table` to `app` (fields in `skip` or without a flag are left out). Given
// values go to (*values)[key], checked against the field's rule on a default-constructed S.
// --help shows each field's default in S, or `defaults_from` ("the preset") when the command
// takes its defaults from elsewhere.
template <typename S>
void AddTableFlags(CLI::App* app, const OptionTable<S>& table, Json* values,
                   const std::set<std::string>& skip = {}, const std::string& defaults_from = "") {
  for (const OptionField<S>& f : table.fields()) {
    if (f.flag.empty() || skip.contains(f.key)) continue;
    std::string help = f.expected.empty() ? f.help : f.help + " (" + f.expected + ")";
    if (f.type != OptionValue<bool>::kExpected) {
      help += "; default " + (defaults_from.empty() ? f.print(S{}) : defaults_from + "'s");
    }
    const OptionField<S>* field = &f;
    if (f.type == OptionValue<bool>::kExpected) {
      const bool negated = f.flag.rfind("--no-", 0) == 0;
      app->add_flag_callback(f.flag, [field, values, negated]() {
        (*values)[field->key] = !negated;
      }, negated ? "do not " + help : help);
      continue;
    }
    app->add_option_function<std::string>(
        f.flag,
        [field, values](const std::string& text) {
          const Json value = ParseFlagValue(field->flag, field->type, text);
          S scratch;
          try {
            field->from_json(&scratch, value, field->flag);
          } catch (const UserError& e) {
            throw CLI::ValidationError(field->flag, e.what());
          }
          std::string error;
          if (!field->check(scratch, &error)) {
            throw CLI::ValidationError(field->flag, field->expected + " (got " + text + ")");
          }
          (*values)[field->key] = value;
        },
        help);
  }
}

}  // namespace plantnerf::cli

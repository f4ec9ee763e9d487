// Options declared once (after COLMAP's option registration and Ceres's one-line rules): each
// options struct has one table of fields — JSON key, member, rule, help text and, optionally, a
// command-line flag — and the table gives its IsValid, ToJson and UpdateFromJson/FromJson. The
// CLI builds its flags from the same table (app/plantnerf/option_flags.h), so adding an option
// is one line in the table plus its use.
//
//   const OptionTable<MyOptions>& MyOptions::Table() {
//     static const OptionTable<MyOptions> table = OptionTable<MyOptions>()
//         .Add("iterations", &MyOptions::iterations, rules::InRange<int64_t>(1, 10'000'000),
//              "optimisation steps", "--iters");
//     return table;
//   }
//
// Rule messages read "<key>: <why> (got <value>)", the style of every IsValid here.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/util/check.h"
#include "core/util/json.h"

namespace plantnerf {

// How an option value of type T is read from and written to JSON, described and printed.
template <typename T, typename Enable = void>
struct OptionValue;

// Integers (bool excluded): a JSON integer within T's range.
template <typename T>
struct OptionValue<T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>>> {
  static constexpr const char* kExpected = "an integer";
  static Json ToJson(const T& v) { return v; }
  static T FromJson(const Json& j, const std::string& where) {
    if (j.is_number_integer() || j.is_number_unsigned()) {
      if constexpr (std::is_unsigned_v<T>) {
        if (j.is_number_integer() && j.get<int64_t>() < 0) {
          throw UserError(where, "must not be negative", DescribeJson(j), "an unsigned integer");
        }
        const uint64_t u = j.get<uint64_t>();
        if (u <= static_cast<uint64_t>(std::numeric_limits<T>::max())) return static_cast<T>(u);
      } else {
        const bool fits = j.is_number_unsigned()
                              ? j.get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<T>::max())
                              : j.get<int64_t>() >= static_cast<int64_t>(std::numeric_limits<T>::min()) &&
                                    j.get<int64_t>() <= static_cast<int64_t>(std::numeric_limits<T>::max());
        if (fits) return static_cast<T>(j.get<int64_t>());
      }
      throw UserError(where, "integer out of range", DescribeJson(j), kExpected);
    }
    throw UserError(where, "has the wrong type", DescribeJson(j), kExpected);
  }
  static std::string Print(const T& v) { return std::to_string(v); }
};

// Floating point: a finite JSON number.
template <typename T>
struct OptionValue<T, std::enable_if_t<std::is_floating_point_v<T>>> {
  static constexpr const char* kExpected = "a finite number";
  static Json ToJson(const T& v) { return v; }
  static T FromJson(const Json& j, const std::string& where) {
    if (!j.is_number()) throw UserError(where, "has the wrong type", DescribeJson(j), kExpected);
    const double d = j.get<double>();
    if (!std::isfinite(d)) throw UserError(where, "not finite", DescribeJson(j), kExpected);
    return static_cast<T>(d);
  }
  static std::string Print(const T& v) { return fmt::format("{}", v); }
};

// Booleans.
template <>
struct OptionValue<bool> {
  static constexpr const char* kExpected = "true or false";
  static Json ToJson(bool v) { return v; }
  static bool FromJson(const Json& j, const std::string& where) {
    if (!j.is_boolean()) throw UserError(where, "has the wrong type", DescribeJson(j), kExpected);
    return j.get<bool>();
  }
  static std::string Print(bool v) { return v ? "true" : "false"; }
};

// Strings.
template <>
struct OptionValue<std::string> {
  static constexpr const char* kExpected = "a string";
  static Json ToJson(const std::string& v) { return v; }
  static std::string FromJson(const Json& j, const std::string& where) {
    if (!j.is_string()) throw UserError(where, "has the wrong type", DescribeJson(j), kExpected);
    return j.get<std::string>();
  }
  static std::string Print(const std::string& v) { return "\"" + v + "\""; }
};

// Paths, as strings.
template <>
struct OptionValue<std::filesystem::path> {
  static constexpr const char* kExpected = "a path (string)";
  static Json ToJson(const std::filesystem::path& v) { return v.string(); }
  static std::filesystem::path FromJson(const Json& j, const std::string& where) {
    return OptionValue<std::string>::FromJson(j, where);
  }
  static std::string Print(const std::filesystem::path& v) { return "\"" + v.string() + "\""; }
};

// Fixed-size arrays of numbers (a background colour: 3 floats).
template <typename E, size_t N>
struct OptionValue<std::array<E, N>> {
  static constexpr const char* kExpected = "an array of numbers";
  static Json ToJson(const std::array<E, N>& v) {
    Json j = Json::array();
    for (const E& e : v) j.push_back(e);
    return j;
  }
  static std::array<E, N> FromJson(const Json& j, const std::string& where) {
    if (!j.is_array() || j.size() != N) {
      throw UserError(where, "wrong length or type", DescribeJson(j), fmt::format("{} numbers", N));
    }
    std::array<E, N> out{};
    for (size_t i = 0; i < N; ++i) out[i] = OptionValue<E>::FromJson(j[i], where);
    return out;
  }
  static std::string Print(const std::array<E, N>& v) { return fmt::format("[{}]", fmt::join(v, ", ")); }
};

// Variable-length arrays of numbers (empty: "not given").
template <typename E>
struct OptionValue<std::vector<E>, std::enable_if_t<std::is_arithmetic_v<E>>> {
  static constexpr const char* kExpected = "an array of numbers";
  static Json ToJson(const std::vector<E>& v) {
    Json j = Json::array();
    for (const E& e : v) j.push_back(e);
    return j;
  }
  static std::vector<E> FromJson(const Json& j, const std::string& where) {
    if (!j.is_array()) throw UserError(where, "has the wrong type", DescribeJson(j), kExpected);
    std::vector<E> out;
    for (const Json& e : j) out.push_back(OptionValue<E>::FromJson(e, where));
    return out;
  }
  static std::string Print(const std::vector<E>& v) { return fmt::format("[{}]", fmt::join(v, ", ")); }
};

// A rule on one value: `ok` says whether it holds, `why` says what is expected ("must be > 0").
template <typename T>
struct OptionRule {
  std::function<bool(const T&)> ok;  // null: any value
  std::string why;                   // the requirement, for messages and --help
};

// Shared rules. Each `why` reads as the end of "<key> …" and is printed in --help.
namespace rules {

// Any value.
template <typename T>
OptionRule<T> Any() {
  return {nullptr, ""};
}
// lo ≤ v ≤ hi (and finite for floating point).
template <typename T>
OptionRule<T> InRange(T lo, T hi) {
  return {[lo, hi](const T& v) { return v >= lo && v <= hi; },
          fmt::format("must lie in [{}, {}]", lo, hi)};
}
// lo < v ≤ hi.
template <typename T>
OptionRule<T> InHalfOpenRange(T lo, T hi) {
  return {[lo, hi](const T& v) { return v > lo && v <= hi; },
          fmt::format("must lie in ({}, {}]", lo, hi)};
}
// lo ≤ v < hi.
template <typename T>
OptionRule<T> InRightOpenRange(T lo, T hi) {
  return {[lo, hi](const T& v) { return v >= lo && v < hi; },
          fmt::format("must lie in [{}, {})", lo, hi)};
}
// v > 0 and at most `hi` (a stated upper bound for every count).
template <typename T>
OptionRule<T> Positive(T hi) {
  return {[hi](const T& v) { return v > T(0) && v <= hi; }, fmt::format("must lie in (0, {}]", hi)};
}
// 0 ≤ v ≤ hi.
template <typename T>
OptionRule<T> NonNegative(T hi) {
  return InRange<T>(T(0), hi);
}
// A non-empty string.
inline OptionRule<std::string> NonEmpty() {
  return {[](const std::string& v) { return !v.empty(); }, "must not be empty"};
}
// One of the listed strings.
inline OptionRule<std::string> OneOf(std::vector<std::string> names) {
  const std::string list = fmt::format("{}", fmt::join(names, ", "));
  return {[names](const std::string& v) {
            for (const auto& n : names) {
              if (v == n) return true;
            }
            return false;
          },
          "must be one of " + list};
}
// Every element in [lo, hi].
template <typename E, size_t N>
OptionRule<std::array<E, N>> EachInRange(E lo, E hi) {
  return {[lo, hi](const std::array<E, N>& v) {
            for (const E& e : v) {
              if (!(e >= lo && e <= hi)) return false;
            }
            return true;
          },
          fmt::format("each value must lie in [{}, {}]", lo, hi)};
}

}  // namespace rules

// One field of an options struct S (type-erased: the table holds fields of every type).
template <typename S>
struct OptionField {
  std::string key;       // JSON key (the member's name)
  std::string help;      // one line for --help and the docs
  std::string flag;      // command-line flag ("--iters"); empty: not on the command line
  std::string expected;  // the rule's requirement ("must lie in [1, 10]"); empty: any value
  std::string type;      // what a JSON value must be ("an integer")
  std::function<Json(const S&)> to_json;                                      // member → JSON
  std::function<void(S*, const Json&, const std::string& where)> from_json;   // JSON → member
  std::function<bool(const S&, std::string* error)> check;                    // the rule
  std::function<std::string(const S&)> print;                                 // value for messages
  bool written_when_set = false;  // ToJson leaves it out while it has its default value
  Json default_json;              // its default (for written_when_set)
};

// The fields of an options struct (see the file comment).
template <typename S>
class OptionTable {
 public:
  // A field stored in member `member` of S.
  template <typename T>
  OptionTable&& Add(std::string key, T S::*member, OptionRule<T> rule, std::string help,
                    std::string flag = "") && {
    return std::move(*this).template AddWith<T>(
        std::move(key), [member](S& s) -> T& { return s.*member; }, std::move(rule),
        std::move(help), std::move(flag));
  }
  // A field reached through `get` (a member of a member: `s.adam.beta1`).
  template <typename T, typename Get>
  OptionTable&& AddWith(std::string key, Get get, OptionRule<T> rule, std::string help,
                        std::string flag = "") && {
    return std::move(*this).template AddConverted<T>(
        std::move(key), [get](const S& s) { return T(get(const_cast<S&>(s))); },
        [get](S* s, const T& v) { get(*s) = v; }, std::move(rule), std::move(help),
        std::move(flag));
  }
  // A field of type T kept in some other form in S (an enum stored by name, a C array): `read`
  // gives the value as T, `write` stores one back.
  template <typename T>
  OptionTable&& AddConverted(std::string key, std::function<T(const S&)> read,
                             std::function<void(S*, const T&)> write, OptionRule<T> rule,
                             std::string help, std::string flag = "") && {
    OptionField<S> f;
    f.key = key;
    f.help = std::move(help);
    f.flag = std::move(flag);
    f.expected = rule.why;
    f.type = OptionValue<T>::kExpected;
    f.to_json = [read](const S& s) { return OptionValue<T>::ToJson(read(s)); };
    f.from_json = [write](S* s, const Json& j, const std::string& where) {
      write(s, OptionValue<T>::FromJson(j, where));
    };
    f.print = [read](const S& s) { return OptionValue<T>::Print(read(s)); };
    f.check = [read, key, rule](const S& s, std::string* error) {
      const T v = read(s);
      if (!rule.ok || rule.ok(v)) return true;
      if (error) *error = fmt::format("{}: {} (got {})", key, rule.why, OptionValue<T>::Print(v));
      return false;
    };
    fields_.push_back(std::move(f));
    return std::move(*this);
  }
  // The field added last is written by ToJson only when it differs from its default: an option
  // added after configs, checkpoints and records were written leaves their JSON unchanged.
  OptionTable&& WrittenWhenSet() && {
    THROW_CHECK(!fields_.empty());
    fields_.back().written_when_set = true;
    fields_.back().default_json = fields_.back().to_json(S{});
    return std::move(*this);
  }
  // A rule over the whole struct (several fields together), checked after the fields' rules.
  OptionTable&& AddCheck(std::function<bool(const S&, std::string* error)> check) && {
    checks_.push_back(std::move(check));
    return std::move(*this);
  }

  // Every field's rule, then the struct-level checks; the first failure goes to *error.
  bool IsValid(const S& s, std::string* error) const {
    for (const auto& f : fields_) {
      if (!f.check(s, error)) return false;
    }
    for (const auto& c : checks_) {
      if (!c(s, error)) return false;
    }
    return true;
  }
  // Every field under its key.
  Json ToJson(const S& s) const {
    Json j = Json::object();
    for (const auto& f : fields_) {
      Json v = f.to_json(s);
      if (f.written_when_set && v == f.default_json) continue;
      j[f.key] = std::move(v);
    }
    return j;
  }
  // Overrides the fields present in `j`. Throws UserError naming `context` and the key for a
  // value of the wrong type or an unknown key (`what` names the struct in that message).
  void UpdateFromJson(S* s, const Json& j, const std::string& context,
                      const std::string& what = "option") const {
    if (j.is_null()) return;
    if (!j.is_object()) throw UserError(context, "must be a JSON object", DescribeJson(j), "an object");
    for (auto it = j.begin(); it != j.end(); ++it) {
      const OptionField<S>* f = Find(it.key());
      if (f == nullptr) {
        throw UserError(context, "unknown " + what + " \"" + it.key() + "\"",
                        DescribeJson(it.value()), "one of: " + KeyList());
      }
      f->from_json(s, it.value(), context + ": " + it.key());
    }
  }
  // Defaults overridden by `j`.
  S FromJson(const Json& j, const std::string& context, const std::string& what = "option") const {
    S s;
    UpdateFromJson(&s, j, context, what);
    return s;
  }
  // The field with JSON key `key`, or null.
  const OptionField<S>* Find(const std::string& key) const {
    for (const auto& f : fields_) {
      if (f.key == key) return &f;
    }
    return nullptr;
  }
  // All fields, in declaration order.
  const std::vector<OptionField<S>>& fields() const { return fields_; }
  // "a, b, c": the keys, for messages.
  std::string KeyList() const {
    std::string out;
    for (const auto& f : fields_) out += (out.empty() ? "" : ", ") + f.key;
    return out;
  }

 private:
  std::vector<OptionField<S>> fields_;
  std::vector<std::function<bool(const S&, std::string*)>> checks_;
};

}  // namespace plantnerf

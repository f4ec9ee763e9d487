// The options table: one declaration gives IsValid, ToJson and FromJson, with messages that name
// the key, the value and the rule.
#include "core/util/options.h"

#include <gtest/gtest.h>

namespace plantnerf {
namespace {

struct Demo {
  int64_t steps = 10;
  double rate = 0.5;
  bool flag = true;
  std::string mode = "a";
  float colour[3] = {0.0f, 0.5f, 1.0f};
  struct Inner {
    double weight = 2.0;
  } inner;
};

const OptionTable<Demo>& DemoTable() {
  static const OptionTable<Demo> table =
      OptionTable<Demo>()
          .Add("steps", &Demo::steps, rules::Positive<int64_t>(1000), "steps", "--steps")
          .Add("rate", &Demo::rate, rules::InHalfOpenRange(0.0, 1.0), "rate")
          .Add("flag", &Demo::flag, rules::Any<bool>(), "a switch")
          .Add("mode", &Demo::mode, rules::OneOf({"a", "b"}), "mode")
          .AddConverted<std::array<float, 3>>(
              "colour", [](const Demo& d) { return std::array<float, 3>{d.colour[0], d.colour[1], d.colour[2]}; },
              [](Demo* d, const std::array<float, 3>& v) { std::copy(v.begin(), v.end(), d->colour); },
              rules::EachInRange<float, 3>(0.0f, 1.0f), "colour")
          .AddWith<double>("weight", [](Demo& d) -> double& { return d.inner.weight; },
                           rules::InRange(0.0, 10.0), "nested weight")
          .AddCheck([](const Demo& d, std::string* error) {
            return d.mode != "b" || d.steps > 5 ? true : FailValidation(error, "mode b needs steps > 5");
          });
  return table;
}

TEST(OptionTable, DefaultsAreValidAndRoundTrip) {
  const Demo d;
  std::string error;
  EXPECT_TRUE(DemoTable().IsValid(d, &error)) << error;
  const Json j = DemoTable().ToJson(d);
  EXPECT_EQ(j.size(), 6u);
  EXPECT_EQ(j["steps"], 10);
  EXPECT_EQ(j["colour"], Json::array({0.0, 0.5, 1.0}));
  EXPECT_EQ(j["weight"], 2.0);
  Demo other;
  other.steps = 99;
  other.inner.weight = 7;
  other.colour[1] = 0.25f;
  const Demo back = DemoTable().FromJson(DemoTable().ToJson(other), "test");
  EXPECT_EQ(back.steps, 99);
  EXPECT_EQ(back.inner.weight, 7);
  EXPECT_EQ(back.colour[1], 0.25f);
}

TEST(OptionTable, RuleMessagesNameKeyValueAndRule) {
  Demo d;
  d.steps = 0;
  std::string error;
  EXPECT_FALSE(DemoTable().IsValid(d, &error));
  EXPECT_EQ(error, "steps: must lie in (0, 1000] (got 0)");
  d.steps = 1001;
  EXPECT_FALSE(DemoTable().IsValid(d, &error));
  d = Demo();
  d.rate = 0.0;
  EXPECT_FALSE(DemoTable().IsValid(d, &error));
  EXPECT_EQ(error, "rate: must lie in (0, 1] (got 0)");
  d = Demo();
  d.mode = "c";
  EXPECT_FALSE(DemoTable().IsValid(d, &error));
  EXPECT_EQ(error, "mode: must be one of a, b (got \"c\")");
  d = Demo();
  d.colour[2] = 2.0f;
  EXPECT_FALSE(DemoTable().IsValid(d, &error));
  EXPECT_NE(error.find("colour: each value must lie in [0, 1]"), std::string::npos) << error;
  d = Demo();
  d.mode = "b";
  d.steps = 3;
  EXPECT_FALSE(DemoTable().IsValid(d, &error));
  EXPECT_EQ(error, "mode b needs steps > 5");
}

TEST(OptionTable, BadJsonNamesContextAndKey) {
  Demo d;
  try {
    DemoTable().UpdateFromJson(&d, Json{{"stepz", 3}}, "preset.json: training", "training option");
    FAIL() << "unknown key accepted";
  } catch (const UserError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("preset.json: training"), std::string::npos) << what;
    EXPECT_NE(what.find("unknown training option \"stepz\""), std::string::npos) << what;
    EXPECT_NE(what.find("steps, rate"), std::string::npos) << what;
  }
  EXPECT_THROW(DemoTable().UpdateFromJson(&d, Json{{"steps", "ten"}}, "ctx"), UserError);
  EXPECT_THROW(DemoTable().UpdateFromJson(&d, Json{{"steps", 1.5}}, "ctx"), UserError);
  EXPECT_THROW(DemoTable().UpdateFromJson(&d, Json{{"rate", "x"}}, "ctx"), UserError);
  EXPECT_THROW(DemoTable().UpdateFromJson(&d, Json{{"colour", {1, 2}}}, "ctx"), UserError);
  EXPECT_THROW(DemoTable().UpdateFromJson(&d, Json::array(), "ctx"), UserError);
  // Integers out of the member's range are errors, not wrap-arounds.
  struct Small {
    int n = 0;
  };
  const auto small = OptionTable<Small>().Add("n", &Small::n, rules::Any<int>(), "n");
  Small s;
  EXPECT_THROW(small.UpdateFromJson(&s, Json{{"n", int64_t{1} << 40}}, "ctx"), UserError);
  EXPECT_EQ(s.n, 0);
  small.UpdateFromJson(&s, Json{{"n", -7}}, "ctx");
  EXPECT_EQ(s.n, -7);
  // Absent keys keep their values; a partial update touches only what it names.
  d = Demo();
  DemoTable().UpdateFromJson(&d, Json{{"rate", 0.25}}, "ctx");
  EXPECT_EQ(d.rate, 0.25);
  EXPECT_EQ(d.steps, 10);
}

// An option added later is written only when set, so the JSON of older runs does not change.
TEST(OptionTable, WrittenWhenSetKeepsOlderJsonUnchanged) {
  struct Later {
    int a = 1;
    int added = 0;
  };
  const auto table = OptionTable<Later>()
                         .Add("a", &Later::a, rules::Any<int>(), "a")
                         .Add("added", &Later::added, rules::NonNegative(10), "added later")
                         .WrittenWhenSet();
  Later l;
  EXPECT_EQ(table.ToJson(l), Json({{"a", 1}}));
  l.added = 3;
  EXPECT_EQ(table.ToJson(l), Json({{"a", 1}, {"added", 3}}));
  EXPECT_EQ(table.FromJson(table.ToJson(l), "ctx").added, 3);
  EXPECT_EQ(table.FromJson(Json{{"a", 2}}, "ctx").added, 0);
}

TEST(OptionTable, FieldsCarryHelpFlagAndRule) {
  const OptionField<Demo>* steps = DemoTable().Find("steps");
  ASSERT_NE(steps, nullptr);
  EXPECT_EQ(steps->flag, "--steps");
  EXPECT_EQ(steps->expected, "must lie in (0, 1000]");
  EXPECT_EQ(steps->type, std::string("an integer"));
  EXPECT_EQ(DemoTable().Find("nope"), nullptr);
  EXPECT_EQ(DemoTable().KeyList(), "steps, rate, flag, mode, colour, weight");
}

}  // namespace
}  // namespace plantnerf

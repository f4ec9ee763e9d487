// TrainStageOptions' record (project.json's stages.train.options): FromJson reads back every field
// ToJson writes, missing keys keep the defaults, and a bad value is a UserError naming the file,
// the key, the value and what was expected.
#include <gtest/gtest.h>

#include <string>

#include "core/pipeline/train_stage.h"
#include "core/util/check.h"

namespace plantnerf::pipeline {
namespace {

// Every field ToJson writes changed from its default.
TrainStageOptions NonDefaultOptions() {
  TrainStageOptions o;
  o.input = "/tmp/plantnerf_dataset";
  o.preset = "balanced";
  o.iterations = 1234;
  o.time_budget_s = 95.5;
  o.learning_rate = 0.0025;
  o.batch_rays = 2048;
  o.seed = 7;
  o.loss = "beta_nll";
  o.early_stop = false;
  o.background = {1.0, 0.5, 0.25};
  o.downscale = 2;
  o.holdout_every = 5;
  o.max_frames = 40;
  return o;
}

// The message of the UserError that FromJson throws for `record` ("" when it throws none).
std::string FromJsonError(const Json& record) {
  try {
    TrainStageOptions::FromJson(record, "p/project.json: stages.train.options");
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

TEST(TrainStageOptionsJson, RoundTripKeepsEveryField) {
  const TrainStageOptions o = NonDefaultOptions();
  const Json record = o.ToJson();
  // Each of them really differs from the default in the record, so a field FromJson forgets
  // makes the round trip differ.
  const Json defaults = TrainStageOptions().ToJson();
  for (const char* key : {"input", "downscale", "holdout_every", "max_frames"}) {
    EXPECT_NE(record[key], defaults[key]) << key;
  }
  for (const auto& [key, value] : record["overrides"].items()) {
    if (key != "threads") {
      EXPECT_NE(defaults["overrides"].value(key, Json()), value) << key;
    }
  }
  EXPECT_EQ(record["overrides"].size(), 10u) << record.dump();  // 9 overrides + threads

  // Through the text of a file, as project.json is read back.
  const Json reread = Json::parse(record.dump());
  const TrainStageOptions back = TrainStageOptions::FromJson(reread, "project.json");
  EXPECT_EQ(back.ToJson().dump(), record.dump());
  EXPECT_EQ(back.input, o.input);
  EXPECT_EQ(back.iterations, o.iterations);
  EXPECT_EQ(back.seed, o.seed);
  EXPECT_EQ(back.background, o.background);
  EXPECT_FALSE(back.early_stop);
}

TEST(TrainStageOptionsJson, MissingAndUnknownKeysKeepTheDefaults) {
  const Json defaults = TrainStageOptions().ToJson();
  EXPECT_EQ(TrainStageOptions::FromJson(Json::object(), "old").ToJson(), defaults);
  const Json older = {{"overrides", {{"preset", "paper"}, {"threads", 4}, {"future_key", 1}}},
                      {"downscale", nullptr},
                      {"unknown", "x"}};
  const TrainStageOptions o = TrainStageOptions::FromJson(older, "old");
  EXPECT_EQ(o.preset, "paper");
  EXPECT_EQ(o.downscale, TrainStageOptions().downscale);
  EXPECT_EQ(o.holdout_every, TrainStageOptions().holdout_every);
  EXPECT_TRUE(o.background.empty());
  EXPECT_TRUE(o.early_stop);
}

TEST(TrainStageOptionsJson, BadValuesNameTheFileTheKeyAndTheValue) {
  const Json good = NonDefaultOptions().ToJson();
  EXPECT_EQ(FromJsonError(good), "");
  struct Case {
    const char* key;         // under "overrides" when `in_overrides`
    bool in_overrides;
    Json value;
    const char* expected;    // a piece of the message: the value found or what was expected
  };
  const Case cases[] = {
      {"downscale", false, "two", "string"},
      {"downscale", false, -1, "≥ 0"},  // 0 is automatic
      {"downscale", false, 1.5, "integer"},
      {"holdout_every", false, -1, "≥ 0"},
      {"max_frames", false, true, "integer"},
      {"input", false, 3, "a path"},
      {"preset", true, "", "preset"},
      {"iterations", true, "many", "integer"},
      {"time_budget_s", true, -5.0, "≥ 0"},
      {"learning_rate", true, "fast", "number"},
      {"batch_rays", true, 1e12, "integer"},
      {"batch_rays", true, int64_t{1} << 40, "integer in [0, "},
      {"seed", true, -3, "≥ 0"},
      {"loss", true, "l1", "nll, beta_nll or mse"},
      {"early_stop", true, 0, "true or false"},
      {"background", true, "white", "[r, g, b]"},
      {"background", true, Json::array({1.0, 1.0}), "array of 2"},
      {"background", true, Json::array({1.0, 2.0, 0.0}), "number 2"},
  };
  for (const Case& c : cases) {
    Json bad = good;
    (c.in_overrides ? bad["overrides"] : bad)[c.key] = c.value;
    const std::string message = FromJsonError(bad);
    SCOPED_TRACE(std::string(c.key) + " = " + c.value.dump() + ": " + message);
    ASSERT_FALSE(message.empty());
    EXPECT_NE(message.find("p/project.json"), std::string::npos);
    EXPECT_NE(message.find(std::string("\"") + c.key + "\""), std::string::npos);
    EXPECT_NE(message.find(c.expected), std::string::npos);
    if (c.in_overrides) {
      EXPECT_NE(message.find("overrides"), std::string::npos);
    }
  }
  EXPECT_NE(FromJsonError(Json::array()).find("not a JSON object"), std::string::npos);
  Json not_object = good;
  not_object["overrides"] = "none";
  EXPECT_NE(FromJsonError(not_object).find("overrides"), std::string::npos);
}

}  // namespace
}  // namespace plantnerf::pipeline

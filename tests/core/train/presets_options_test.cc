#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "core/train/presets.h"
#include "core/train/train_options.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {

TEST(TrainOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(TrainOptions().IsValid(&error)) << error;
}

TEST(TrainOptions, InvalidValuesNameTheField) {
  std::string error;
  TrainOptions o;
  o.iterations = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("iterations"), std::string::npos) << error;
  o = TrainOptions();
  o.lr_decay = "step";
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("lr_decay"), std::string::npos) << error;
  o = TrainOptions();
  o.background[1] = 2.0f;
  EXPECT_FALSE(o.IsValid(&error));
}

TEST(TrainOptions, PlantRayFractionTakesZeroAndRefusesOne) {
  TrainOptions o;
  std::string error;
  o.plant_ray_fraction = 0.0;  // uniform sampling
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.plant_ray_fraction = 0.99;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  for (double bad : {1.0, -0.1}) {
    o.plant_ray_fraction = bad;
    EXPECT_FALSE(o.IsValid(&error)) << bad;
    EXPECT_NE(error.find("plant_ray_fraction"), std::string::npos) << error;
    EXPECT_NE(error.find("[0, 1)"), std::string::npos) << error;
  }
}

TEST(TrainOptions, DistortionWeightIsDelayedThenRamped) {
  TrainOptions o;
  o.lambda_distortion = 0.01;
  EXPECT_EQ(o.DistortionWeightAt(0), 0.01);  // no delay: full weight from step 0 (the old rule)
  o.distortion_delay_steps = 100;
  o.distortion_ramp_steps = 100;
  EXPECT_EQ(o.DistortionWeightAt(0), 0.0);
  EXPECT_EQ(o.DistortionWeightAt(99), 0.0);
  EXPECT_EQ(o.DistortionWeightAt(100), 0.0);
  EXPECT_DOUBLE_EQ(o.DistortionWeightAt(150), 0.005);
  EXPECT_EQ(o.DistortionWeightAt(200), 0.01);
  EXPECT_EQ(o.DistortionWeightAt(5000), 0.01);
  o.distortion_ramp_steps = 0;
  EXPECT_EQ(o.DistortionWeightAt(99), 0.0);
  EXPECT_EQ(o.DistortionWeightAt(100), 0.01);
  std::string error;
  o.distortion_delay_steps = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("distortion_delay_steps"), std::string::npos) << error;
  o.distortion_delay_steps = 0;
  o.distortion_ramp_steps = -5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("distortion_ramp_steps"), std::string::npos) << error;
}

TEST(TrainOptions, JsonRoundTrip) {
  TrainOptions a;
  a.iterations = 1234;
  a.distortion_delay_steps = 77;
  a.distortion_ramp_steps = 33;
  a.loss.kind = LossKind::kBetaNll;
  a.background[2] = 1.0f;
  a.seed = 99;
  TrainOptions b;
  b.UpdateFromJson(a.ToJson(), "test");
  EXPECT_EQ(b.ToJson(), a.ToJson());
}

TEST(TrainOptions, UnknownKeyAndWrongTypeAreUserErrors) {
  TrainOptions o;
  EXPECT_THROW(o.UpdateFromJson(Json{{"iteratoins", 5}}, "p.json: training"), UserError);
  EXPECT_THROW(o.UpdateFromJson(Json{{"iterations", "many"}}, "p.json: training"), UserError);
  EXPECT_THROW(o.UpdateFromJson(Json{{"loss", "l1"}}, "p.json: training"), UserError);
  try {
    o.UpdateFromJson(Json{{"iteratoins", 5}}, "p.json: training");
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("iteratoins"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("p.json"), std::string::npos);
  }
}

// The table declares every training option once: the JSON keys are the ones presets, configs
// and checkpoints have always used, and every count states its upper bound.
TEST(TrainOptions, TableKeysAndBounds) {
  const std::vector<std::string> keys = {
      "preset", "iterations", "time_budget_s", "batch_rays", "seed", "threads", "learning_rate",
      "lr_warmup_steps", "lr_decay", "lr_decay_start_fraction", "lr_final_factor", "adam_beta1",
      "adam_beta2", "adam_epsilon", "weight_decay", "decoupled_weight_decay", "loss",
      "beta_nll_exponent", "min_beta", "mse_warmup_steps", "lambda_distortion",
      "distortion_delay_steps", "distortion_ramp_steps", "coarse_loss_weight",
      "frequency_annealing", "annealing_fraction", "occupancy_update_interval",
      "occupancy_warmup_interval", "warmup_march_step_factor", "bounds_margin", "auto_capacity",
      "background", "eval_interval", "eval_rays", "early_stop", "early_stop_patience",
      "early_stop_min_delta_db", "heldout_image_eval", "heldout_image_eval_max_samples",
      "snapshot_interval", "max_rollbacks", "checkpoint_interval", "log_interval"};
  const Json j = TrainOptions().ToJson();
  EXPECT_EQ(j.size(), keys.size());
  for (const std::string& k : keys) EXPECT_TRUE(j.contains(k)) << k;
  for (const auto& f : TrainOptions::Table().fields()) {
    if (f.type == std::string("an integer") && f.key != "seed") {  // any seed is a seed
      EXPECT_NE(f.expected.find(", "), std::string::npos) << f.key << " states no upper bound";
    }
  }
  TrainOptions o;
  o.batch_rays = 0;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "batch_rays: must lie in (0, 4194304] (got 0)");
  o = TrainOptions();
  o.iterations = int64_t{1} << 40;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("iterations: must lie in (0, 100000000]"), std::string::npos) << error;
}

TEST(Presets, MergeJsonIsRecursive) {
  const Json base = {{"a", 1}, {"o", {{"x", 1}, {"y", 2}}}, {"arr", {1, 2}}};
  const Json over = {{"o", {{"y", 3}}}, {"arr", {5}}, {"b", true}};
  const Json m = MergeJson(base, over);
  EXPECT_EQ(m["a"], 1);
  EXPECT_EQ(m["o"]["x"], 1);
  EXPECT_EQ(m["o"]["y"], 3);
  EXPECT_EQ(m["arr"], Json({5}));
  EXPECT_EQ(m["b"], true);
}

class PresetDirTest : public ::testing::Test {
 protected:
  void SetUp() override { setenv("PLANTNERF_PRESET_DIR", dir_.path().c_str(), 1); }
  void TearDown() override { unsetenv("PLANTNERF_PRESET_DIR"); }
  testing::TempDir dir_;
};

TEST_F(PresetDirTest, ParentChainByNameAndPath) {
  WriteFileAtomic(dir_ / "base.json", R"({"training": {"iterations": 10, "batch_rays": 64}, "field": {"otype": "A", "w": 1}})");
  WriteFileAtomic(dir_ / "child.json", R"({"parent": "base", "training": {"iterations": 20}})");
  WriteFileAtomic(dir_ / "sub/grandchild.json", R"({"parent": "../child.json", "field": {"w": 3}})");
  const Json j = LoadPreset((dir_ / "sub/grandchild.json").string());
  EXPECT_EQ(j["training"]["iterations"], 20);
  EXPECT_EQ(j["training"]["batch_rays"], 64);
  EXPECT_EQ(j["field"]["otype"], "A");
  EXPECT_EQ(j["field"]["w"], 3);
  EXPECT_FALSE(j.contains("parent"));
  EXPECT_EQ(j["preset_chain"], Json({"grandchild", "child", "base"}));
  EXPECT_EQ(LoadPreset("child")["name"], "child");
  EXPECT_EQ(AvailablePresets(), (std::vector<std::string>{"base", "child"}));
}

TEST_F(PresetDirTest, CycleUnknownNameAndBadParentAreUserErrors) {
  WriteFileAtomic(dir_ / "a.json", R"({"parent": "b"})");
  WriteFileAtomic(dir_ / "b.json", R"({"parent": "a"})");
  WriteFileAtomic(dir_ / "c.json", R"({"parent": 3})");
  EXPECT_THROW(LoadPreset("a"), UserError);
  EXPECT_THROW(LoadPreset("c"), UserError);
  try {
    LoadPreset("nope");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("a, b, c"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace plantnerf::train

// Batch manifests: a good one parses with defaults and overrides applied; every kind of bad
// manifest is a UserError naming the file and the key.
#include <gtest/gtest.h>

#include "core/pipeline/batch.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf::pipeline {
namespace {
namespace fs = std::filesystem;

class Manifest : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteFileAtomic(dir_ / "videos/p1.mp4", "not really a video");
    WriteFileAtomic(dir_ / "videos/p2.mp4", "");
  }
  fs::path Write(const std::string& text) {
    WriteFileAtomic(dir_ / "m.json", text);
    return dir_ / "m.json";
  }
  // The message of the UserError ReadBatchManifest throws ("" when it does not throw).
  std::string Error(const std::string& text) {
    try {
      ReadBatchManifest(Write(text));
    } catch (const UserError& e) {
      return e.what();
    }
    return "";
  }
  testing::TempDir tmp_;
  fs::path dir_ = tmp_.path();
};

TEST_F(Manifest, DefaultsOverridesAndRelativePaths) {
  const BatchManifest m = ReadBatchManifest(Write(R"({
    "name": "b1",
    "defaults": {"preset": "fast", "n": 20, "time_budget": "2m", "mesh_resolution": 64},
    "plants": [
      {"name": "p1", "input": "videos/p1.mp4", "role": "calibration"},
      {"name": "p2", "input": "videos/p2.mp4", "role": "test", "n": 15, "time_budget": 30}
    ]})"));
  EXPECT_EQ(m.name, "b1");
  ASSERT_EQ(m.plants.size(), 2u);
  EXPECT_EQ(m.plants[0].options.num_frames, 20);
  EXPECT_DOUBLE_EQ(m.plants[0].options.time_budget_s, 120.0);
  EXPECT_EQ(m.plants[0].options.mesh_resolution, 64);
  EXPECT_EQ(m.plants[0].options.input, dir_ / "videos/p1.mp4");
  EXPECT_EQ(m.plants[1].options.num_frames, 15);
  EXPECT_DOUBLE_EQ(m.plants[1].options.time_budget_s, 30.0);
  EXPECT_EQ(m.plants[1].role, "test");
}

TEST_F(Manifest, BadManifestsNameFileAndKey) {
  const std::string file = (dir_ / "m.json").string();
  const auto expect = [&](const std::string& text, const std::string& part) {
    const std::string error = Error(text);
    EXPECT_NE(error.find(file), std::string::npos) << text << " → " << error;
    EXPECT_NE(error.find(part), std::string::npos) << text << " → " << error;
  };
  expect("{\"name\": ", "m.json");  // not JSON
  expect("[]", "not a JSON object");
  expect(R"({"plants": []})", "name");
  expect(R"({"name": "b", "plants": []})", "plants");
  expect(R"({"name": "b", "plants": [{"name": "p1", "input": "videos/p1.mp4", "role": "judge"}]})",
         "plants[0].role");
  expect(R"({"name": "b", "plants": [{"name": "../x", "input": "videos/p1.mp4", "role": "test"}]})",
         "plants[0].name");
  expect(R"({"name": "b", "plants": [{"name": "p", "input": "videos/p1.mp4", "role": "test"},
                                     {"name": "p", "input": "videos/p2.mp4", "role": "test"}]})",
         "duplicate");
  expect(R"({"name": "b", "plants": [{"name": "p", "input": "videos/none.mp4", "role": "test"}]})",
         "none.mp4");
  expect(R"({"name": "b", "plants": [{"name": "p", "role": "test"}]})", "input");
  expect(R"({"name": "b", "plants": [{"name": "p", "input": "videos/p1.mp4", "role": "test", "nn": 3}]})",
         "unknown option \"nn\"");
  expect(R"({"name": "b", "defaults": {"n": "many"}, "plants": [{"name": "p", "input": "videos/p1.mp4", "role": "test"}]})",
         "defaults");
  expect(R"({"name": "b", "plants": [{"name": "p", "input": "videos/p1.mp4", "role": "test", "n": 1}]})",
         "plants[0]");
  expect(R"({"name": "b", "extra": 1, "plants": []})", "unknown key \"extra\"");
  EXPECT_NE(Error("{}").find("m.json"), std::string::npos);
}

}  // namespace
}  // namespace plantnerf::pipeline

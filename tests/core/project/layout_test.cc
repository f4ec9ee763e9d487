// The project layout: every path of a project folder from one place, relative paths for moved
// folders, the maps index and the ground-truth lookup shared by eval and the viewer.
#include "core/project/layout.h"

#include <gtest/gtest.h>

#include "core/io/image.h"
#include "core/project/project_files.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf::project {
namespace {
namespace fs = std::filesystem;

TEST(ProjectLayout, PathsBelowTheRoot) {
  const ProjectLayout p("/data/plant7");
  EXPECT_EQ(p.CheckpointFile(), fs::path("/data/plant7/model/checkpoint.bin"));
  EXPECT_EQ(p.ModelConfigFile(), fs::path("/data/plant7/model/config.json"));
  EXPECT_EQ(p.MapsIndexFile(), fs::path("/data/plant7/maps/uncertainty.json"));
  EXPECT_EQ(p.ResidualsFile(), fs::path("/data/plant7/maps/residuals.bin"));
  EXPECT_EQ(p.PosesTransformsFile(), fs::path("/data/plant7/poses/transforms.json"));
  EXPECT_EQ(p.TraitsFile(), fs::path("/data/plant7/mesh/traits.json"));
  EXPECT_EQ(p.GuidanceFile(), fs::path("/data/plant7/guidance.json"));
  EXPECT_EQ(p.RecordFile(), fs::path("/data/plant7/project.json"));
  EXPECT_EQ(CheckpointFileIn("/x/model"), fs::path("/x/model/checkpoint.bin"));
}

TEST(ProjectLayout, RelativeAndResolveRoundTrip) {
  const ProjectLayout p("/data/plant7");
  EXPECT_EQ(p.Relative("/data/plant7/model/checkpoint.bin"), fs::path("model/checkpoint.bin"));
  EXPECT_EQ(p.Relative("/elsewhere/scan"), fs::path("/elsewhere/scan"));  // outside: unchanged
  EXPECT_EQ(p.Resolve("model/checkpoint.bin"), fs::path("/data/plant7/model/checkpoint.bin"));
  EXPECT_EQ(p.Resolve("/elsewhere/scan"), fs::path("/elsewhere/scan"));
  const ProjectLayout moved("/scratch/plant7");
  EXPECT_EQ(moved.Resolve(p.Relative(p.CheckpointFile())), moved.CheckpointFile());
}

TEST(MapsIndex, ReadsViewsAndNamesTheFileOnError) {
  testing::TempDir dir;
  const ProjectLayout p(dir.path());
  fs::create_directories(p.MapsDir());
  WriteMapsIndex(p.MapsDir(), {{"views",
                                {{{"view", 0}, {"name", "a.png"}, {"stem", "000_a"}, {"heldout", true},
                                  {"width", 4}, {"height", 3}},
                                 {{"view", 1}, {"name", "b.png"}, {"stem", "001_b"}, {"heldout", false},
                                  {"width", 4}, {"height", 3}}}}});
  const MapsIndex index = ReadMapsIndex(p);
  ASSERT_EQ(index.views.size(), 2u);
  EXPECT_EQ(index.views[1].stem, "001_b");
  ASSERT_EQ(index.HeldoutViews().size(), 1u);
  EXPECT_EQ(index.HeldoutViews()[0].width * index.HeldoutViews()[0].height, 12);
  WriteJsonFile(p.MapsIndexFile(), {{"views", {{{"stem", 3}}}}});
  try {
    ReadMapsIndex(p);
    FAIL() << "a stem of the wrong type was accepted";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(p.MapsIndexFile().string()), std::string::npos) << e.what();
  }
  WriteJsonFile(p.MapsIndexFile(), Json::object());
  EXPECT_THROW(ReadMapsIndex(p), UserError);
}

TEST(GroundTruthFinder, OneSetOfRules) {
  testing::TempDir dir;
  const ProjectLayout p(dir.path());
  fs::create_directories(p.FramesDir());
  fs::create_directories(p.ModelDir());
  Image img(4, 3, 3);
  SaveImage(p.FramesDir() / "f1.png", img);
  WriteModelConfig(p.ModelDir(), {{"data", {{"downscale", 2}}}});
  GroundTruthFinder finder(p);
  const auto f1 = finder.Find("images/f1.png");  // by file name in frames/
  ASSERT_TRUE(f1.has_value());
  EXPECT_EQ(f1->path.filename(), "f1.png");
  EXPECT_EQ(f1->downscale, 2);
  EXPECT_FALSE(finder.Find("missing.png").has_value());
  EXPECT_FALSE(finder.Find("").has_value());
}

}  // namespace
}  // namespace plantnerf::project

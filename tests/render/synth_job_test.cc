#include "render/synth_job.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <map>
#include <set>

#include "core/io/mesh_io.h"
#include "core/io/transforms_json.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/testing.h"
#ifdef PLANTNERF_TEST_HAVE_FRAMES
#include "core/frames/frame_source.h"
#endif

namespace plantnerf::render {
namespace {

namespace fs = std::filesystem;

SynthJobOptions SmallJob(uint64_t seed) {
  SynthJobOptions o;
  o.plant.species = synth::Species::kRosette;
  o.plant.seed = seed;
  o.trajectory.num_frames = 12;
  o.trajectory.width = 160;
  o.trajectory.height = 120;
  o.backend = Backend::kOsMesa;
  return o;
}

TEST(SynthJobOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(SynthJobOptions().IsValid(&error)) << error;
  EXPECT_TRUE(SynthBatchOptions().IsValid(&error)) << error;
  SynthBatchOptions bad;
  bad.species = "cactus";
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("cactus"), std::string::npos);
}

TEST(SynthJob, WritesAConsistentPlantProject) {
  testing::TempDir dir;
  const SynthSummary s = RunSynthJob(SmallJob(7), dir / "plant");
  const fs::path p = dir / "plant";
  for (const char* f : {"video.mp4", "transforms.json", "gt_mesh.ply", "traits.json", "synth.json",
                        "images/00000.png", "images/00011.png", "masks/00011.png"}) {
    EXPECT_TRUE(fs::is_regular_file(p / f)) << f;
  }
  EXPECT_EQ(s.frames, 12);
  EXPECT_FALSE(s.video_codec.empty());
  // No temporary files are left behind.
  for (const auto& f : testing::ListFiles(p)) EXPECT_EQ(f.find(".tmp"), std::string::npos) << f;

  // The exact cameras round-trip through transforms.json.
  const Dataset d = ReadTransformsJson(p / "transforms.json");
  ASSERT_EQ(d.frames.size(), 12u);
  ASSERT_EQ(d.cameras.size(), 1u);
  EXPECT_EQ(d.cameras[0].width, 160);
  const Json synth = ReadJsonFile(p / "synth.json");
  EXPECT_EQ(synth.at("summary").at("frames"), 12);

  // The GT mesh keeps labels and per-vertex regions; masks hold the same labels.
  const TriangleMesh mesh = ReadPly(p / "gt_mesh.ply");
  EXPECT_EQ(mesh.NumFaces(), s.num_faces);
  EXPECT_EQ(mesh.face_labels.size(), mesh.NumFaces());
  ASSERT_TRUE(mesh.vertex_scalars.count("region"));
  ASSERT_TRUE(mesh.vertex_scalars.count("edge_distance_m"));
  const cv::Mat mask = cv::imread((p / "masks/00003.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mask.type(), CV_8UC1);
  double max_label = 0;
  cv::minMaxLoc(mask, nullptr, &max_label);
  EXPECT_GE(max_label, 2);
  EXPECT_LE(max_label, 3);
  const cv::Mat frame = cv::imread((p / "images/00003.png").string());
  EXPECT_EQ(frame.cols, 160);
  EXPECT_EQ(frame.rows, 120);

#ifdef PLANTNERF_TEST_HAVE_FRAMES
  // The frame-selection decoder reads the video back, frame for frame.
  auto source = frames::OpenFrameSource(p / "video.mp4");
  cv::Mat decoded;
  int n = 0;
  while (source->Next(&decoded)) {
    EXPECT_EQ(decoded.cols, 160);
    ++n;
  }
  EXPECT_EQ(n, 12);
#endif
}

TEST(SynthJob, SameSeedSameBytesDifferentSeedDifferentPlant) {
  testing::TempDir dir;
  RunSynthJob(SmallJob(11), dir / "a");
  RunSynthJob(SmallJob(11), dir / "b");
  RunSynthJob(SmallJob(12), dir / "c");
  for (const char* f : {"gt_mesh.ply", "images/00005.png", "masks/00005.png", "traits.json"}) {
    EXPECT_EQ(ReadFileToString(dir / "a" / f), ReadFileToString(dir / "b" / f)) << f;
    EXPECT_NE(ReadFileToString(dir / "a" / f), ReadFileToString(dir / "c" / f)) << f;
  }
  // A shorter run into the same folder leaves no frames of the longer one behind.
  SynthJobOptions shorter = SmallJob(11);
  shorter.trajectory.num_frames = 4;
  RunSynthJob(shorter, dir / "a");
  EXPECT_TRUE(fs::exists(dir / "a" / "images" / "00003.png"));
  EXPECT_FALSE(fs::exists(dir / "a" / "images" / "00004.png"));
  EXPECT_FALSE(fs::exists(dir / "a" / "masks" / "00011.png"));
}

TEST(SynthJob, BatchWritesAManifestWithBothRolesPerSpecies) {
  testing::TempDir dir;
  SynthBatchOptions o;
  o.job = SmallJob(1);
  o.job.trajectory.num_frames = 3;
  o.job.write_video = false;
  o.count = 6;
  RunSynthBatch(o, dir / "bench");
  const Json m = ReadJsonFile(dir / "bench" / "manifest.json");
  ASSERT_EQ(m.at("plants").size(), 6u);
  std::map<std::string, std::set<std::string>> roles;
  for (const auto& p : m.at("plants")) {
    roles[p.at("species").get<std::string>()].insert(p.at("role").get<std::string>());
    EXPECT_TRUE(fs::is_regular_file(dir / "bench" / p.at("path").get<std::string>() / "gt_mesh.ply"));
  }
  ASSERT_EQ(roles.size(), 3u);
  for (const auto& [species, r] : roles) EXPECT_EQ(r.size(), 2u) << species;
}

TEST(SynthCli, BadArgumentsGiveClearErrorsAndNoOutput) {
  testing::TempDir dir;
  if (!fs::exists(testing::PlantnerfBinary())) GTEST_SKIP() << "plantnerf binary not built";
  auto r = testing::RunPlantnerf("synth --species cactus -o " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cactus"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("synth --background 2,0,0 -o " + (dir / "y").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--background"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("synth --gl vulkan -o " + (dir / "z").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(testing::ListFiles(dir.path()).empty());
  r = testing::RunPlantnerf("--json synth --species strap-leaf --frames 4 --width 64 --height 48 -o " +
                            (dir / "ok").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"strap-leaf\""), std::string::npos);
}

TEST(SynthCli, GlfwWindowBackendUnderXvfb) {
  if (!fs::exists(testing::PlantnerfBinary())) GTEST_SKIP() << "plantnerf binary not built";
  if (testing::RunCommand("command -v xvfb-run").exit_code != 0) GTEST_SKIP() << "xvfb-run not installed";
  testing::TempDir dir;
  const auto r = testing::RunCommand("xvfb-run -a " + testing::PlantnerfBinary().string() +
                                     " --json synth --gl glfw --frames 3 --width 64 --height 48 -o " +
                                     (dir / "w").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"gl_backend\": \"glfw"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_regular_file(dir / "w" / "masks" / "00002.png"));
}

}  // namespace
}  // namespace plantnerf::render

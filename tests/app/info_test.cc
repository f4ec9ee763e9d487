// `plantnerf info` through the real binary: the acceptance datasets of issue #2, the built-in
// sample, and malformed inputs (non-zero exit, a message naming the file, no partial output).
#include <gtest/gtest.h>

#include "core/io/image.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::RunPlantnerf;
using testing::TempDir;

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

Json RunInfoJson(const fs::path& dataset) {
  const auto r = RunPlantnerf("info " + Quote(dataset) + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  Json j = Json::parse(r.output, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << r.output;
  return j;
}

fs::path SampleDir() { return fs::path(PLANTNERF_RESOURCE_DIR) / "samples/tiny-orbit"; }

TEST(InfoCli, BuiltInSample) {
  const auto r = RunPlantnerf("info " + Quote(SampleDir()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("frames:      4"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("PINHOLE 48x36"), std::string::npos) << r.output;
  const Json j = RunInfoJson(SampleDir());
  EXPECT_EQ(j["num_frames"], 4);
  EXPECT_EQ(j["units"], "m");
  EXPECT_NEAR(j["orbit"]["radius"].get<double>(), 2.0, 1e-6);
  EXPECT_NEAR(j["look_at"]["point"][2].get<double>(), 0.3, 1e-6);
}

TEST(InfoCli, Fox) {
  PLANTNERF_SHARED_DATA_OR_SKIP(fox, "instant-ngp-fox");
  const auto r = RunPlantnerf("info " + Quote(fox));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("frames:      67"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("resolution:  1080x1920"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("k1=0.0578421"), std::string::npos) << r.output;
  const Json j = RunInfoJson(fox);
  EXPECT_EQ(j["num_frames"], 67);
  EXPECT_EQ(j["format"], "transforms.json");
  ASSERT_EQ(j["cameras"].size(), 1u);
  EXPECT_EQ(j["cameras"][0]["model"], "OPENCV");
  EXPECT_EQ(j["cameras"][0]["width"], 1080);
  EXPECT_EQ(j["cameras"][0]["height"], 1920);
  EXPECT_TRUE(j["cameras"][0]["has_distortion"].get<bool>());
  EXPECT_DOUBLE_EQ(j["cameras"][0]["fx"].get<double>(), 1375.52);
  EXPECT_TRUE(j["look_at"]["ok"].get<bool>());
}

TEST(InfoCli, RomiRealOrbitOf300mm) {
  PLANTNERF_SHARED_DATA_OR_SKIP(dir, "romi-arabidopsis-real");
  const auto r = RunPlantnerf("info " + Quote(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("frames:      60"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("orbit:       radius 300"), std::string::npos) << r.output;
  const Json j = RunInfoJson(dir);
  EXPECT_EQ(j["num_frames"], 60);
  EXPECT_EQ(j["num_cameras"], 1);
  EXPECT_EQ(j["cameras"][0]["model"], "OPENCV");
  EXPECT_EQ(j["units"], "mm");
  ASSERT_TRUE(j["orbit"]["ok"].get<bool>());
  EXPECT_NEAR(j["orbit"]["radius"].get<double>(), 300.0, 5.0);
}

// Acceptance 3 of the capture-path issue: 60 frames, millimetres, the workspace box, the layout
// and how the poses were obtained.
TEST(InfoCli, RomiRealSaysLayoutUnitsWorkspaceAndPoseSource) {
  PLANTNERF_SHARED_DATA_OR_SKIP(dir, "romi-arabidopsis-real");
  const auto r = RunPlantnerf("info " + Quote(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* part : {"frames:      60", "layout:      plantdb", "units:       mm (scan.toml",
                           "poses:       COLMAP (colmap_camera",
                           "bounds:      min (340, 330, -180) max (440, 410, 105) size (100, 80, 285) mm",
                           "workspace box"}) {
    EXPECT_NE(r.output.find(part), std::string::npos) << part << " not in " << r.output;
  }
  const Json j = RunInfoJson(dir);
  EXPECT_EQ(j["layout"], "plantdb");
  EXPECT_EQ(j["bounds"]["min"], Json::array({340.0, 330.0, -180.0}));
  EXPECT_EQ(j["bounds"]["max"], Json::array({440.0, 410.0, 105.0}));
  EXPECT_NE(j["bounds_source"].get<std::string>().find("workspace"), std::string::npos);
}

fs::path RomiFixture(const std::string& name) {
  return fs::path(PLANTNERF_TEST_DATA_DIR) / "romi" / name;
}

TEST(InfoCli, Romi2019LayoutFixture) {
  const auto r = RunPlantnerf("info " + Quote(RomiFixture("imager-2019")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* part : {"frames:      4", "layout:      plant-imager-2019", "radians",
                           "units:       mm", "poses:       COLMAP (colmap_camera",
                           "bounds:      min (340, 330, -180) max (440, 410, 105)"}) {
    EXPECT_NE(r.output.find(part), std::string::npos) << part << " not in " << r.output;
  }
  const Json j = RunInfoJson(RomiFixture("plantdb"));
  EXPECT_EQ(j["layout"], "plantdb");
  EXPECT_EQ(j["units"], "mm");
}

TEST(InfoCli, RomiVirtualHas18Views) {
  PLANTNERF_SHARED_DATA_OR_SKIP(dir, "romi-arabidopsis-virtual");
  const Json j = RunInfoJson(dir);
  EXPECT_EQ(j["num_frames"], 18);
  EXPECT_EQ(j["resolution"], "896x896");
  const Json leaf = [&] {
    const auto r = RunPlantnerf("info " + Quote(dir) + " --channel leaf --json");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return Json::parse(r.output, nullptr, false);
  }();
  EXPECT_EQ(leaf["num_frames"], 18);
}

// ---- malformed inputs through the CLI ----

// A transforms.json scene in `dir` with one 8x6 image and the given matrix.
void WriteScene(const fs::path& dir, const std::string& matrix) {
  SaveImage(dir / "images/a.png", Image(8, 6, 3));
  WriteFileAtomic(dir / "transforms.json",
                  R"({"fl_x": 10, "w": 8, "h": 6, "frames": [{"file_path": "images/a.png", "transform_matrix": )" +
                      matrix + "}]}");
}

void ExpectCleanFailure(const fs::path& dataset, const fs::path& watched_dir,
                        std::initializer_list<std::string> parts) {
  const auto before = testing::ListFiles(watched_dir);
  const auto r = RunPlantnerf("info " + Quote(dataset));
  EXPECT_EQ(r.exit_code, kExitUserError) << r.output;
  EXPECT_NE(r.output.find("error: "), std::string::npos) << r.output;
  for (const auto& p : parts) EXPECT_NE(r.output.find(p), std::string::npos) << p << " not in " << r.output;
  EXPECT_EQ(r.output.find("frames:"), std::string::npos) << "partial output: " << r.output;
  EXPECT_EQ(testing::ListFiles(watched_dir), before);  // nothing written
}

TEST(InfoCli, GoodSyntheticSceneSucceeds) {
  TempDir tmp;
  WriteScene(tmp.path(), "[[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]");
  const auto r = RunPlantnerf("info " + Quote(tmp.path()));
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(InfoCli, NaNInMatrixFails) {
  TempDir tmp;
  WriteScene(tmp.path(), "[[1,0,0,0],[0,NaN,0,0],[0,0,1,5],[0,0,0,1]]");
  ExpectCleanFailure(tmp.path(), tmp.path(), {"transforms.json", "transform_matrix[1][1]", "NaN"});
}

TEST(InfoCli, NonOrthonormalRotationFails) {
  TempDir tmp;
  WriteScene(tmp.path(), "[[1,0.5,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]");
  ExpectCleanFailure(tmp.path(), tmp.path(), {"transforms.json", "not orthonormal"});
}

TEST(InfoCli, MissingImageFails) {
  TempDir tmp;
  WriteScene(tmp.path(), "[[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]");
  fs::remove(tmp / "images/a.png");
  ExpectCleanFailure(tmp.path(), tmp.path(), {"a.png", "image file not found"});
  // --no-image-check describes it anyway.
  EXPECT_EQ(RunPlantnerf("info " + Quote(tmp.path()) + " --no-image-check").exit_code, 0);
}

TEST(InfoCli, EmptyFolderAndMissingPathFail) {
  TempDir tmp;
  fs::create_directories(tmp / "empty");
  ExpectCleanFailure(tmp / "empty", tmp.path(), {"empty", "not a recognised dataset"});
  ExpectCleanFailure(tmp / "nope", tmp.path(), {"nope", "not found"});
}

TEST(InfoCli, TruncatedColmapBinaryFails) {
  TempDir tmp;
  // A minimal binary model: 1 camera, then images.bin cut short.
  std::string cams;
  auto put = [](std::string* s, const auto& v) { s->append(reinterpret_cast<const char*>(&v), sizeof(v)); };
  put(&cams, uint64_t{1});
  put(&cams, uint32_t{1});
  put(&cams, int32_t{1});  // PINHOLE
  put(&cams, uint64_t{8});
  put(&cams, uint64_t{6});
  for (double p : {10.0, 10.0, 4.0, 3.0}) put(&cams, p);
  WriteFileAtomic(tmp / "sparse/0/cameras.bin", cams);
  std::string imgs;
  put(&imgs, uint64_t{1});
  put(&imgs, uint32_t{1});
  put(&imgs, 1.0);  // then nothing
  WriteFileAtomic(tmp / "sparse/0/images.bin", imgs);
  ExpectCleanFailure(tmp.path(), tmp.path(), {"images.bin", "truncated"});
}

TEST(InfoCli, MalformedRomiScansFail) {
  ExpectCleanFailure(RomiFixture("imager-2019-pan-degrees"), RomiFixture("imager-2019-pan-degrees"),
                     {"00000.json", "pose[3] (pan)", "270", "radians"});
  ExpectCleanFailure(RomiFixture("imager-2019-no-camera"), RomiFixture("imager-2019-no-camera"),
                     {"00002.json", "colmap_camera"});
  ExpectCleanFailure(RomiFixture("mixed-layouts"), RomiFixture("mixed-layouts"),
                     {"mixes the two ROMI metadata layouts", "00000_rgb.json", "00002.json"});
}

TEST(InfoCli, MissingArgumentIsAUsageError) {
  const auto r = RunPlantnerf("info");
  EXPECT_EQ(r.exit_code, kExitUsage) << r.output;
}

}  // namespace
}  // namespace plantnerf

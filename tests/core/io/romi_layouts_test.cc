// Both ROMI metadata layouts (plantdb 2021 on; plant-imager 2019-2020) from the made-up scans in
// tests/data/romi (written by its make_fixtures.py), and their malformed variants.
#include <gtest/gtest.h>

#include "core/io/dataset.h"
#include "core/io/romi.h"
#include "core/io/romi_view.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

fs::path Fixture(const std::string& name) {
  return fs::path(PLANTNERF_TEST_DATA_DIR) / "romi" / name;
}

// The UserError message of `fn`, or "" (with a test failure) when it does not throw one.
template <typename Fn>
std::string UserErrorOf(Fn fn) {
  try {
    fn();
  } catch (const UserError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected a UserError, got: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected a UserError";
  return "";
}

void ExpectContains(const std::string& text, std::initializer_list<std::string> parts) {
  for (const auto& p : parts) EXPECT_NE(text.find(p), std::string::npos) << "'" << p << "' not in: " << text;
}

TEST(RomiLayouts, Imager2019ScanReads) {
  const Dataset d = LoadDataset(Fixture("imager-2019"));
  EXPECT_EQ(d.source_format, "romi");
  EXPECT_EQ(d.layout, "plant-imager-2019");
  ExpectContains(d.layout_note, {"radians", "<id>.json"});
  ASSERT_EQ(d.frames.size(), 4u);
  EXPECT_EQ(d.frames[1].name, "00001");
  EXPECT_EQ(d.frames[1].image_path, Fixture("imager-2019") / "images/00001.png");
  ASSERT_EQ(d.cameras.size(), 1u);
  EXPECT_EQ(d.cameras[0].width, 8);
  EXPECT_EQ(d.cameras[0].fx, 7.0);
  // No scan.toml: millimetres because the cameras sit at the CNC positions of the poses.
  EXPECT_EQ(d.units, "mm");
  ExpectContains(d.units_source, {"CNC positions"});
  ExpectContains(d.pose_source, {"COLMAP (colmap_camera", "so the world is the scanner's frame"});
  EXPECT_NEAR((CameraCenterInWorld(d.frames[1].cam_from_world) - Eigen::Vector3d(375, 75, 80)).norm(),
              0.0, 1e-6);
  EXPECT_EQ(d.bounds.min, Eigen::Vector3d(340, 330, -180));
  EXPECT_EQ(d.bounds.max, Eigen::Vector3d(440, 410, 105));
  ExpectContains(d.bounds_source, {"workspace", "metadata/images.json"});
}

TEST(RomiLayouts, BothLayoutsGiveTheSameCameras) {
  const Dataset old_scan = LoadDataset(Fixture("imager-2019"));
  const Dataset new_scan = LoadDataset(Fixture("plantdb"));
  EXPECT_EQ(new_scan.layout, "plantdb");
  EXPECT_EQ(new_scan.units, "mm");
  ExpectContains(new_scan.units_source, {"scan.toml"});
  ASSERT_EQ(old_scan.frames.size(), new_scan.frames.size());
  for (size_t i = 0; i < old_scan.frames.size(); ++i) {
    EXPECT_EQ(new_scan.frames[i].name, old_scan.frames[i].name + "_rgb");
    EXPECT_TRUE(old_scan.frames[i].cam_from_world.ToMatrix().isApprox(
        new_scan.frames[i].cam_from_world.ToMatrix(), 1e-12));
  }
  EXPECT_EQ(old_scan.cameras[0], new_scan.cameras[0]);
}

TEST(RomiLayouts, ABrokenScanTomlIsSaidNotSilent) {
  EXPECT_EQ(LoadDataset(Fixture("plantdb")).units_source.find("broken"), std::string::npos);
  for (const std::string broken : {std::string("[Scan.scanner.cnc\nport = 1\n"),
                                   std::string("[Scan]\nthis line is not toml\n"),
                                   std::string("[Scan]\nposes = [1, 2,\n"), std::string("\n")}) {
    TempDir dir;
    fs::copy(Fixture("plantdb"), dir / "scan", fs::copy_options::recursive);
    WriteFileAtomic(dir / "scan" / "scan.toml", broken);
    const Dataset d = LoadDataset(dir / "scan");
    ExpectContains(d.units_source, {"scan.toml is broken"});
  }
}

TEST(RomiLayouts, ScannerAnglesAreReadInEachLayoutsUnit) {
  for (const char* name : {"imager-2019/metadata/images/00001.json",
                           "plantdb/metadata/images/00001_rgb.json"}) {
    const fs::path path = Fixture(name);
    const RomiViewHeader h = ReadRomiViewHeader(ReadJsonFile(path), path);
    ASSERT_TRUE(h.scanner_pan_rad.has_value()) << name;
    EXPECT_NEAR(*h.scanner_pan_rad, 0.0, 1e-9) << name;  // view 1 has pan 0 in both
    EXPECT_EQ(h.channel, "rgb");
  }
  const fs::path p3 = Fixture("imager-2019/metadata/images/00003.json");
  EXPECT_NEAR(*ReadRomiViewHeader(ReadJsonFile(p3), p3).scanner_pan_rad, M_PI, 1e-9);
  const fs::path q3 = Fixture("plantdb/metadata/images/00003_rgb.json");
  EXPECT_NEAR(*ReadRomiViewHeader(ReadJsonFile(q3), q3).scanner_pan_rad, M_PI, 1e-9);
}

TEST(RomiLayouts, PanInDegreesWhereRadiansAreExpectedIsAnError) {
  const std::string msg = UserErrorOf([] { LoadDataset(Fixture("imager-2019-pan-degrees")); });
  ExpectContains(msg, {"00000.json", "pose[3] (pan)", "270", "radians", "looks like degrees"});
}

TEST(RomiLayouts, MissingCameraBlockNamesTheFile) {
  const std::string msg = UserErrorOf([] { LoadDataset(Fixture("imager-2019-no-camera")); });
  ExpectContains(msg, {"00002.json", "missing key \"colmap_camera\""});
}

TEST(RomiLayouts, AMixOfLayoutsIsAnError) {
  const std::string msg = UserErrorOf([] { LoadDataset(Fixture("mixed-layouts")); });
  ExpectContains(msg, {"metadata/images", "mixes the two ROMI metadata layouts", "00000_rgb.json",
                       "00002.json"});
}

TEST(RomiLayouts, The2019LayoutHasRgbViewsOnly) {
  LoadDatasetOptions o;
  o.romi_channel = "leaf";
  const std::string msg = UserErrorOf([&] { LoadDataset(Fixture("imager-2019"), o); });
  ExpectContains(msg, {"rgb views only", "leaf"});
}

// A copy of a fixture in `tmp` whose json `file` is replaced by `edit(json)`.
fs::path EditedCopy(const TempDir& tmp, const std::string& fixture, const std::string& file,
                    const std::function<void(Json*)>& edit) {
  const fs::path dir = tmp / fixture;
  fs::copy(Fixture(fixture), dir, fs::copy_options::recursive);
  const fs::path path = dir / "metadata/images" / file;
  Json j = ReadJsonFile(path);
  edit(&j);
  WriteJsonFile(path, j);
  return dir;
}

TEST(RomiLayouts, CamerasOutsideTheScannerFrameAreNotMillimetres) {
  TempDir tmp;
  const fs::path dir = tmp / "imager-2019";
  fs::copy(Fixture("imager-2019"), dir, fs::copy_options::recursive);
  for (int i = 0; i < 4; ++i) {  // an unaligned COLMAP model: the same cameras at 1/100 scale
    const fs::path path = dir / "metadata/images" / fmt::format("{:05d}.json", i);
    Json j = ReadJsonFile(path);
    for (auto& t : j["colmap_camera"]["tvec"]) t = t.get<double>() * 0.01;
    WriteJsonFile(path, j);
  }
  const Dataset d = LoadDataset(dir);
  EXPECT_EQ(d.units, "unknown");
  ExpectContains(d.pose_source, {"NOT the scanner's frame"});
  ExpectContains(d.units_source, {"not at the scanner's millimetre positions"});
}

TEST(RomiLayouts, MalformedPosesAndUnknownLayoutsNameTheFile) {
  {
    TempDir tmp;
    const fs::path dir = EditedCopy(tmp, "imager-2019", "00001.json",
                                    [](Json* j) { (*j)["pose"] = Json::array({1, 2, 3, 0}); });
    ExpectContains(UserErrorOf([&] { LoadDataset(dir); }),
                   {"00001.json: pose", "is not [x, y, z, pan, tilt]", "5 numbers"});
  }
  {
    TempDir tmp;
    const fs::path dir = EditedCopy(tmp, "imager-2019", "00001.json",
                                    [](Json* j) { (*j)["pose"][4] = 30.0; });
    ExpectContains(UserErrorOf([&] { LoadDataset(dir); }), {"00001.json: pose[4] (tilt)", "30"});
  }
  {
    TempDir tmp;
    const fs::path dir =
        EditedCopy(tmp, "imager-2019", "00002.json", [](Json* j) { j->erase("pose"); });
    ExpectContains(UserErrorOf([&] { LoadDataset(dir); }),
                   {"00002.json", "cannot tell which ROMI layout", "\"channel\"", "\"pose\""});
  }
  {
    TempDir tmp;  // degrees are fine in the plantdb layout, a string is not
    const fs::path dir = EditedCopy(tmp, "plantdb", "00001_rgb.json",
                                    [](Json* j) { (*j)["approximate_pose"][3] = "east"; });
    ExpectContains(UserErrorOf([&] { LoadDataset(dir); }), {"00001_rgb.json: approximate_pose[3]"});
  }
}

TEST(RomiLayouts, RealScanIsPlantDbInTheScannerFrame) {
  PLANTNERF_SHARED_DATA_OR_SKIP(dir, "romi-arabidopsis-real");
  const Dataset d = LoadDataset(dir);
  EXPECT_EQ(d.layout, "plantdb");
  EXPECT_EQ(d.units, "mm");
  ExpectContains(d.pose_source, {"COLMAP (colmap_camera", "so the world is the scanner's frame"});
  ExpectContains(d.bounds_source, {"workspace"});
}

TEST(RomiLayouts, VirtualScanIsInSceneUnits) {
  PLANTNERF_SHARED_DATA_OR_SKIP(dir, "romi-arabidopsis-virtual");
  const Dataset d = LoadDataset(dir);
  EXPECT_EQ(d.layout, "plantdb");
  EXPECT_EQ(d.units, "unknown");
  ExpectContains(d.pose_source, {"exact cameras"});
  ExpectContains(d.units_source, {"virtual scan"});
}

}  // namespace
}  // namespace plantnerf

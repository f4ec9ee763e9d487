// Malformed inputs: each must give a UserError whose message names the file and the problem
// (never a crash, an InvariantError or a silent success).
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "core/io/colmap_model.h"
#include "core/io/dataset.h"
#include "core/io/image.h"
#include "core/io/transforms_json.h"
#include "core/util/file.h"
#include "tests/core/io/io_test_util.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

// Runs `fn`, expects a UserError whose message contains every string in `parts`.
template <typename Fn>
void ExpectUserError(Fn fn, std::initializer_list<std::string> parts) {
  try {
    fn();
    ADD_FAILURE() << "expected a UserError";
  } catch (const UserError& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected a UserError, got: " << e.what();
  }
}

const char* kGoodMatrix = "[[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]";

// A valid transforms.json scene with one 8x6 image, with `frame_extra` spliced into the frame
// and `top` as the intrinsics.
fs::path WriteScene(const TempDir& tmp, const std::string& top, const std::string& matrix = kGoodMatrix,
                    const std::string& frame_extra = "") {
  SaveImage(tmp / "images/a.png", Image(8, 6, 3));
  const std::string text = "{" + top + (top.empty() ? "" : ",") +
                           R"("frames": [{"file_path": "images/a.png", "transform_matrix": )" + matrix +
                           frame_extra + "}]}";
  WriteFileAtomic(tmp / "transforms.json", text);
  return tmp / "transforms.json";
}
const std::string kGoodTop = R"("fl_x": 10, "fl_y": 10, "cx": 4, "cy": 3, "w": 8, "h": 6)";

TEST(Malformed, GoodSceneLoads) {
  TempDir tmp;
  EXPECT_NO_THROW(LoadDataset(WriteScene(tmp, kGoodTop)));
}

TEST(Malformed, MissingFramesKey) {
  TempDir tmp;
  WriteFileAtomic(tmp / "transforms.json", R"({"fl_x": 10, "w": 8, "h": 6})");
  ExpectUserError([&] { LoadDataset(tmp.path()); }, {"transforms.json", "missing key \"frames\""});
}

TEST(Malformed, MissingTransformMatrix) {
  TempDir tmp;
  WriteFileAtomic(tmp / "transforms.json",
                  "{" + kGoodTop + R"(, "frames": [{"file_path": "images/a.png"}]})");
  ExpectUserError([&] { LoadDataset(tmp.path()); },
                  {"transforms.json", "frames[0]", "missing key \"transform_matrix\""});
}

TEST(Malformed, MissingFocalLength) {
  TempDir tmp;
  ExpectUserError([&] { LoadDataset(WriteScene(tmp, R"("w": 8, "h": 6)")); },
                  {"transforms.json", "missing key \"fl_x\""});
}

TEST(Malformed, NaNInMatrix) {
  TempDir tmp;
  const fs::path p = WriteScene(tmp, kGoodTop, "[[1,0,0,0],[0,NaN,0,0],[0,0,1,5],[0,0,0,1]]");
  ExpectUserError([&] { LoadDataset(p); },
                  {"transforms.json", "frames[0].transform_matrix[1][1]", "NaN"});
}

TEST(Malformed, NonOrthonormalRotation) {
  TempDir tmp;
  const fs::path p = WriteScene(tmp, kGoodTop, "[[2,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]");
  ExpectUserError([&] { LoadDataset(p); }, {"transforms.json", "transform_matrix", "not orthonormal"});
}

TEST(Malformed, ReflectionIsNotARotation) {
  TempDir tmp;
  const fs::path p = WriteScene(tmp, kGoodTop, "[[-1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]");
  ExpectUserError([&] { LoadDataset(p); }, {"transforms.json", "determinant"});
}

TEST(Malformed, MatrixWrongShapeAndBadLastRow) {
  TempDir tmp;
  ExpectUserError([&] { LoadDataset(WriteScene(tmp, kGoodTop, "[[1,0,0],[0,1,0],[0,0,1]]")); },
                  {"transforms.json", "transform_matrix", "columns"});
  ExpectUserError(
      [&] { LoadDataset(WriteScene(tmp, kGoodTop, "[[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,1,1]]")); },
      {"transforms.json", "last row"});
}

TEST(Malformed, ImageSizeDoesNotMatchCamera) {
  TempDir tmp;
  const fs::path p = WriteScene(tmp, R"("fl_x": 10, "w": 16, "h": 12)");
  ExpectUserError([&] { LoadDataset(p); }, {"a.png", "image size does not match", "8x6", "16x12"});
}

TEST(Malformed, MissingImageFile) {
  TempDir tmp;
  const fs::path p = WriteScene(tmp, kGoodTop);
  fs::remove(tmp / "images/a.png");
  ExpectUserError([&] { LoadDataset(p); }, {"images/a.png", "image file not found", "transforms.json"});
  LoadDatasetOptions no_check;
  no_check.check_images_exist = false;
  no_check.check_image_size = false;
  EXPECT_NO_THROW(LoadDataset(p, no_check));
}

TEST(Malformed, EmptyFolder) {
  TempDir tmp;
  fs::create_directories(tmp / "empty");
  ExpectUserError([&] { LoadDataset(tmp / "empty"); }, {"empty", "not a recognised dataset", "empty folder"});
}

TEST(Malformed, DatasetPathDoesNotExist) {
  TempDir tmp;
  ExpectUserError([&] { LoadDataset(tmp / "nope"); }, {"nope", "not found"});
}

TEST(Malformed, CorruptJpeg) {
  TempDir tmp;
  const fs::path p = WriteScene(tmp, kGoodTop);
  std::string text = ReadFileToString(p);
  text.replace(text.find("images/a.png"), 12, "images/b.jpg");
  WriteFileAtomic(p, text);
  WriteFileAtomic(tmp / "images/b.jpg", std::string("\xFF\xD8\xFF\xE0 this is not a jpeg", 24));
  ExpectUserError([&] { LoadDataset(p); }, {"b.jpg", "cannot decode image"});
  ExpectUserError([&] { LoadImage(tmp / "images/b.jpg"); }, {"b.jpg", "cannot decode image"});
  WriteFileAtomic(tmp / "images/c.png", "garbage");
  ExpectUserError([&] { LoadImage(tmp / "images/c.png"); }, {"c.png", "cannot decode"});
  ExpectUserError([&] { LoadImage(tmp / "images/none.png"); }, {"none.png", "not found"});
}

TEST(Malformed, ZeroFocalLength) {
  TempDir tmp;
  ExpectUserError([&] { LoadDataset(WriteScene(tmp, R"("fl_x": 0, "w": 8, "h": 6)")); },
                  {"transforms.json", "frames[0]", "focal length"});
}

TEST(Malformed, MalformedJson) {
  TempDir tmp;
  WriteFileAtomic(tmp / "transforms.json", R"({"fl_x": 10, "frames": [ {"file_path": "a.png", )");
  ExpectUserError([&] { LoadDataset(tmp.path()); }, {"transforms.json"});
}

TEST(Malformed, NegativeOrZeroWidth) {
  TempDir tmp;
  ExpectUserError([&] { LoadDataset(WriteScene(tmp, R"("fl_x": 10, "w": -8, "h": 6)")); },
                  {"transforms.json", "frames[0].w", "positive integer"});
  ExpectUserError([&] { LoadDataset(WriteScene(tmp, R"("fl_x": 10, "w": 8, "h": 0)")); },
                  {"transforms.json", "frames[0].h", "positive integer"});
}

TEST(Malformed, WrongTypeOfKey) {
  TempDir tmp;
  ExpectUserError([&] { LoadDataset(WriteScene(tmp, R"("fl_x": "ten", "w": 8, "h": 6)")); },
                  {"transforms.json", "fl_x", "not a number", "string"});
}

// ---- COLMAP ----

fs::path WriteColmapScene(const TempDir& tmp, bool binary) {
  const Dataset d = testing::OrbitDataset(3, 2, 0.5, true, tmp / "images", 8, 6);
  testing::WriteImages(d);
  const ColmapModel m = ColmapFromDataset(d, tmp / "images");
  binary ? WriteColmapModelBinary(m, tmp / "sparse/0") : WriteColmapModelText(m, tmp / "sparse/0");
  return tmp / "sparse/0";
}

TEST(Malformed, GoodColmapScenesLoad) {
  TempDir a, b;
  EXPECT_EQ(LoadDataset(WriteColmapScene(a, false)).frames.size(), 3u);
  EXPECT_EQ(LoadDataset(WriteColmapScene(b, true)).frames.size(), 3u);
}

TEST(Malformed, TruncatedColmapBinary) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, true);
  for (const char* name : {"images.bin", "cameras.bin", "points3D.bin"}) {
    const std::string full = ReadFileToString(dir / name);
    WriteFileAtomic(dir / name, full.substr(0, full.size() - 5));
    ExpectUserError([&] { LoadDataset(dir); }, {name, "truncated"});
    WriteFileAtomic(dir / name, full);
  }
}

TEST(Malformed, CorruptCountInColmapBinary) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, true);
  std::string full = ReadFileToString(dir / "images.bin");
  const uint64_t huge = uint64_t(1) << 60;
  std::memcpy(full.data(), &huge, 8);
  WriteFileAtomic(dir / "images.bin", full);
  ExpectUserError([&] { LoadDataset(dir); }, {"images.bin", "corrupt"});
}

TEST(Malformed, UnknownColmapCameraModel) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, false);
  std::string text = ReadFileToString(dir / "cameras.txt");
  text.replace(text.find("OPENCV"), 6, "WEIRD_CAM");
  WriteFileAtomic(dir / "cameras.txt", text);
  ExpectUserError([&] { LoadDataset(dir); }, {"cameras.txt:", "unknown COLMAP camera model", "WEIRD_CAM"});
}

TEST(Malformed, UnknownColmapCameraModelIdInBinary) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, true);
  std::string full = ReadFileToString(dir / "cameras.bin");
  const int32_t bad = 42;
  std::memcpy(full.data() + 8 + 4, &bad, 4);
  WriteFileAtomic(dir / "cameras.bin", full);
  ExpectUserError([&] { LoadDataset(dir); }, {"cameras.bin", "unknown COLMAP camera model id", "42"});
}

TEST(Malformed, UnsupportedColmapCameraModel) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, false);
  std::string text = ReadFileToString(dir / "cameras.txt");
  text.replace(text.find("OPENCV"), 6, "OPENCV_FISHEYE");
  WriteFileAtomic(dir / "cameras.txt", text);
  ExpectUserError([&] { LoadDataset(dir); }, {"sparse/0", "unsupported COLMAP camera model", "OPENCV_FISHEYE"});
}

TEST(Malformed, ColmapWrongParameterCount) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, false);
  WriteFileAtomic(dir / "cameras.txt", "1 PINHOLE 8 6 10 10 4\n");
  ExpectUserError([&] { LoadDataset(dir); }, {"cameras.txt:1", "wrong number of parameters", "got 3", "expected 4"});
}

TEST(Malformed, ColmapTextBadNumberNamesTheLine) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, false);
  std::string text = ReadFileToString(dir / "images.txt");
  // The first image line is line 5 (4 comment lines); break its TX.
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::istringstream fields(lines[4]);
  std::vector<std::string> f;
  for (std::string x; fields >> x;) f.push_back(x);
  f[5] = "1.2.3";
  lines[4] = fmt::format("{}", fmt::join(f, " "));
  WriteFileAtomic(dir / "images.txt", fmt::format("{}\n", fmt::join(lines, "\n")));
  ExpectUserError([&] { LoadDataset(dir); }, {"images.txt:5", "translation component is not a number", "1.2.3"});
}

TEST(Malformed, ColmapImageRefersToUnknownCamera) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, false);
  WriteFileAtomic(dir / "cameras.txt", "7 PINHOLE 8 6 10 10 4 3\n");
  ExpectUserError([&] { LoadDataset(dir); }, {"images.txt", "unknown camera 1"});
}

TEST(Malformed, ColmapNonUnitQuaternion) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, false);
  WriteFileAtomic(dir / "images.txt", "1 2 0 0 0 0 0 5 1 frame_10.png\n\n");
  ExpectUserError([&] { LoadDataset(dir); }, {"images.txt", "non-unit quaternion"});
}

TEST(Malformed, ColmapNaNPose) {
  TempDir tmp;
  const fs::path dir = WriteColmapScene(tmp, false);
  WriteFileAtomic(dir / "images.txt", "1 1 0 0 0 nan 0 5 1 frame_10.png\n\n");
  ExpectUserError([&] { LoadDataset(dir); }, {"images.txt", "non-finite pose"});
}

// ---- ROMI ----

void WriteRomi(const TempDir& tmp, const std::string& block) {
  WriteFileAtomic(tmp / "scan/metadata/images/00000_rgb.json", R"({"channel": "rgb", )" + block + "}");
  SaveImage(tmp / "scan/images/00000_rgb.png", Image(8, 6, 3));
}

TEST(Malformed, RomiMissingCameraBlockOrKeys) {
  TempDir tmp;
  WriteRomi(tmp, R"("shot_id": "0")");
  ExpectUserError([&] { LoadDataset(tmp / "scan"); }, {"00000_rgb.json", "missing key \"camera\""});
  WriteRomi(tmp, R"("camera": {"camera_model": {"model": "OPENCV", "width": 8, "height": 6,
      "params": [10, 10, 4, 3, 0, 0, 0, 0]}, "tvec": [0, 0, 1]})");
  ExpectUserError([&] { LoadDataset(tmp / "scan"); }, {"00000_rgb.json", "missing key \"rotmat\""});
}

TEST(Malformed, RomiNonOrthonormalRotmat) {
  TempDir tmp;
  WriteRomi(tmp, R"("camera": {"camera_model": {"model": "OPENCV", "width": 8, "height": 6,
      "params": [10, 10, 4, 3, 0, 0, 0, 0]}, "rotmat": [[1,0.2,0],[0,1,0],[0,0,1]], "tvec": [0, 0, 1]})");
  ExpectUserError([&] { LoadDataset(tmp / "scan"); }, {"00000_rgb.json", "rotmat", "not orthonormal"});
}

TEST(Malformed, RomiWrongParamCount) {
  TempDir tmp;
  WriteRomi(tmp, R"("camera": {"camera_model": {"model": "OPENCV", "width": 8, "height": 6,
      "params": [10, 10, 4, 3]}, "rotmat": [[1,0,0],[0,1,0],[0,0,1]], "tvec": [0, 0, 1]})");
  ExpectUserError([&] { LoadDataset(tmp / "scan"); }, {"00000_rgb.json", "wrong number of camera parameters"});
}

}  // namespace
}  // namespace plantnerf

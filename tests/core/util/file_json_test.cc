#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::ListFiles;
using testing::TempDir;

TEST(File, AtomicWriteCreatesParentsAndOverwrites) {
  TempDir tmp;
  const fs::path p = tmp / "a/b/c.txt";
  WriteFileAtomic(p, "hello");
  EXPECT_EQ(ReadFileToString(p), "hello");
  WriteFileAtomic(p, "world!");
  EXPECT_EQ(ReadFileToString(p), "world!");
  EXPECT_EQ(ListFiles(tmp.path()), std::vector<std::string>{"a/b/c.txt"});
}

TEST(File, FailedWriteKeepsPreviousVersion) {
  TempDir tmp;
  const fs::path p = tmp / "keep.txt";
  WriteFileAtomic(p, "v1");
  // The target path exists as a folder: rename must fail and nothing is left behind.
  const fs::path dir_target = tmp / "dir";
  fs::create_directories(dir_target / "x");
  EXPECT_THROW(WriteFileAtomic(dir_target, "v2"), UserError);
  EXPECT_EQ(ReadFileToString(p), "v1");
  EXPECT_EQ(ListFiles(tmp.path()), (std::vector<std::string>{"keep.txt"}));
}

TEST(File, AtomicFileWithoutCommitLeavesNothing) {
  TempDir tmp;
  {
    AtomicFile f(tmp / "out.png");
    EXPECT_EQ(f.temp_path().extension(), ".png");
    std::ofstream(f.temp_path()) << "partial";
  }
  EXPECT_TRUE(ListFiles(tmp.path()).empty());
  {
    AtomicFile f(tmp / "out.png");
    std::ofstream(f.temp_path()) << "full";
    f.Commit();
  }
  EXPECT_EQ(ReadFileToString(tmp / "out.png"), "full");
  AtomicFile nothing(tmp / "none.bin");
  EXPECT_THROW(nothing.Commit(), UserError);
}

TEST(File, MissingFileErrorNamesThePath) {
  try {
    ReadFileToString("/nonexistent/x.json");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.json"), std::string::npos);
  }
  TempDir tmp;
  EXPECT_THROW(RequireFile(tmp.path(), "video"), UserError);
  EXPECT_THROW(RequireDirectory(tmp / "nope", "project"), UserError);
  EXPECT_NO_THROW(RequireDirectory(tmp.path(), "project"));
}

TEST(Json, ReadWriteRoundTrip) {
  TempDir tmp;
  Json j = {{"a", 1.5}, {"b", {1, 2, 3}}, {"c", "text"}};
  WriteJsonFile(tmp / "x.json", j);
  EXPECT_EQ(ReadJsonFile(tmp / "x.json"), j);
}

TEST(Json, ParseErrorsNameFileAndPosition) {
  TempDir tmp;
  WriteFileAtomic(tmp / "bad.json", "{\"a\": 1,, }");
  try {
    ReadJsonFile(tmp / "bad.json");
    FAIL();
  } catch (const UserError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.json"), std::string::npos) << msg;
    EXPECT_NE(msg.find("invalid JSON at byte"), std::string::npos) << msg;
  }
  WriteFileAtomic(tmp / "empty.json", "  \n");
  EXPECT_THROW(ReadJsonFile(tmp / "empty.json"), UserError);
}

TEST(Json, GetReportsMissingKeysAndWrongTypes) {
  const Json j = {{"w", "wide"}, {"h", 480}, {"nan", std::nan("")}};
  EXPECT_EQ(JsonGet<int>(j, "h", "cam.json", "an integer"), 480);
  try {
    JsonGet<int>(j, "w", "cam.json", "an integer");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cam.json: key \"w\" has the wrong type (got string \"wide\", expected an integer)");
  }
  try {
    JsonGet<double>(j, "fl_x", "cam.json", "focal length in pixels");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cam.json: missing key \"fl_x\" (expected focal length in pixels)");
  }
  EXPECT_EQ(JsonGetOr<int>(j, "k", 7, "cam.json", "an integer"), 7);
  // nlohmann stores NaN as a float; serialised JSON has null, which is "absent" for JsonGetOr.
  EXPECT_THROW(JsonGetFinite(j, "nan", "cam.json"), UserError);
}

}  // namespace
}  // namespace plantnerf

// project.json's pieces: fingerprints that change when a file changes, options hashes, and a
// record file that survives a reload and rejects a corrupt file with a message naming it.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "core/pipeline/record_file.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf::pipeline {
namespace {
namespace fs = std::filesystem;

void Touch(const fs::path& path, int seconds_later) {
  fs::last_write_time(path, fs::last_write_time(path) + std::chrono::seconds(seconds_later));
}

TEST(Fingerprint, FileFolderAndMissing) {
  testing::TempDir dir;
  WriteFileAtomic(dir / "a/x.txt", "hello");
  WriteFileAtomic(dir / "a/sub/y.txt", "world!");
  const Json file = FingerprintPath(dir / "a/x.txt");
  EXPECT_EQ(file["kind"], "file");
  EXPECT_EQ(file["bytes"], 5);
  const Json folder = FingerprintPath(dir / "a");
  EXPECT_EQ(folder["kind"], "folder");
  EXPECT_EQ(folder["files"], 2);
  EXPECT_EQ(folder["bytes"], 11);
  EXPECT_EQ(FingerprintPath(dir / "nothing")["kind"], "missing");
  // Same state, same fingerprint.
  EXPECT_EQ(FingerprintPath(dir / "a"), folder);
  // A touched file (same size) changes the file's and the folder's fingerprint.
  Touch(dir / "a/sub/y.txt", 5);
  EXPECT_NE(FingerprintPath(dir / "a"), folder);
  EXPECT_EQ(FingerprintPath(dir / "a/x.txt"), file);
  // So does a new file.
  const Json before = FingerprintPath(dir / "a");
  WriteFileAtomic(dir / "a/z.txt", "");
  EXPECT_NE(FingerprintPath(dir / "a"), before);
}

TEST(OptionsHash, StableAndSensitive) {
  const Json a = {{"n", 30}, {"preset", "fast"}};
  EXPECT_EQ(OptionsHash(a), OptionsHash(Json{{"preset", "fast"}, {"n", 30}}));  // key order
  EXPECT_NE(OptionsHash(a), OptionsHash(Json{{"n", 31}, {"preset", "fast"}}));
  EXPECT_EQ(OptionsHash(a).size(), 16u);
}

TEST(RecordFile, SaveReloadAndCorruptFile) {
  testing::TempDir dir;
  const fs::path path = dir / "project.json";
  {
    RecordFile record(path);
    EXPECT_EQ(record.Stage("train"), nullptr);
    record.json()["input"] = "video.mp4";
    record.SetStage("train", {{"status", "done"}});
    record.Save();
  }
  RecordFile again(path);
  ASSERT_NE(again.Stage("train"), nullptr);
  EXPECT_EQ((*again.Stage("train"))["status"], "done");
  EXPECT_EQ(again.json()["input"], "video.mp4");
  EXPECT_TRUE(again.json().contains("updated"));
  // No temporary files are left next to it.
  EXPECT_EQ(testing::ListFiles(dir.path()), std::vector<std::string>{"project.json"});

  WriteFileAtomic(path, "[1, 2]");
  try {
    RecordFile bad(path);
    FAIL() << "a JSON array was accepted as a project record";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  WriteFileAtomic(path, "{\"stages\": ");
  EXPECT_THROW(RecordFile truncated(path), UserError);
}

}  // namespace
}  // namespace plantnerf::pipeline

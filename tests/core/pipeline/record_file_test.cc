// project.json's pieces: fingerprints that change when a file changes, options hashes, and a
// record file that survives a reload and rejects a corrupt file with a message naming it.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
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

TEST(RecordPaths, InsideTheRootRelativeToTheFolderOutsideAbsolute) {
  RecordPaths paths;
  paths.folder = "/data/batch/plant1";
  paths.root = "/data/batch";
  EXPECT_EQ(paths.Store("/data/batch/plant1/model/checkpoint.bin"), "model/checkpoint.bin");
  EXPECT_EQ(paths.Store("/data/batch/plant1"), ".");
  EXPECT_EQ(paths.Store("/data/batch/calibration"), "../calibration");
  EXPECT_EQ(paths.Store("/data/batch/inputs/../inputs/p1/"), "../inputs/p1");
  EXPECT_EQ(paths.Store("/data/videos/p1.mp4"), "/data/videos/p1.mp4");  // outside: absolute
  EXPECT_EQ(paths.Store("/data/batch2/x"), "/data/batch2/x");            // a prefix is not inside
  EXPECT_EQ(paths.Store("/data/batch/plant1/../../videos/p1.mp4"), "/data/videos/p1.mp4");  // normal
  EXPECT_EQ(paths.Store(""), "");
  const Json options = {{"store", "/data/batch/calibration"}, {"preset", "fast"},
                        {"plants", {"/data/batch/a", "/elsewhere/b"}}, {"n", 30}, {"alpha", 0.1}};
  const Json stored = paths.Relativize(options);
  EXPECT_EQ(stored["store"], "../calibration");
  EXPECT_EQ(stored["preset"], "fast");
  EXPECT_EQ(stored["plants"], Json({"../a", "/elsewhere/b"}));
  EXPECT_EQ(stored["n"], 30);
  // The same options of a moved batch store the same way: the hash does not move with them.
  RecordPaths moved;
  moved.folder = "/scratch/copy/plant1";
  moved.root = "/scratch/copy";
  const Json moved_options = {{"store", "/scratch/copy/calibration"}, {"preset", "fast"},
                              {"plants", {"/scratch/copy/a", "/elsewhere/b"}}, {"n", 30}, {"alpha", 0.1}};
  EXPECT_EQ(OptionsHash(moved.Relativize(moved_options)), OptionsHash(stored));
}

TEST(RecordPaths, FingerprintsOfACopiedFolderMatch) {
  testing::TempDir dir;
  WriteFileAtomic(dir / "a/p/x.txt", "hello");
  RecordFile record(dir / "a/p/project.json");
  record.SetRoot(dir / "a");
  const Json before = FingerprintPath(dir / "a/p/x.txt", &record.paths());
  EXPECT_EQ(before["path"], "x.txt");
  ASSERT_EQ(std::system(("cp -a " + (dir / "a").string() + " " + (dir / "b").string()).c_str()), 0);
  RecordFile copy(dir / "b/p/project.json");
  copy.SetRoot(dir / "b");
  const Json after = FingerprintPath(dir / "b/p/x.txt", &copy.paths());
  EXPECT_EQ(after, before);
  EXPECT_TRUE(SameFingerprint(FingerprintPath(dir / "a/p"), FingerprintPath(dir / "b/p")));
  WriteFileAtomic(dir / "b/p/x.txt", "hello!");
  EXPECT_FALSE(SameFingerprint(FingerprintPath(dir / "b/p/x.txt", &copy.paths()), before));
}

}  // namespace
}  // namespace plantnerf::pipeline

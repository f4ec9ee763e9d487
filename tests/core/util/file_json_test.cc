#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/util/file.h"
#include "core/util/json.h"
#include "core/util/lock_file.h"
#include "core/util/output_paths.h"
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

// Issue 17.1: a rename never replaces something that is not a regular file.
TEST(File, NeverRenamesOverAPipeAFolderOrALink) {
  TempDir tmp;
  ASSERT_EQ(::mkfifo((tmp / "pipe").c_str(), 0644), 0);
  fs::create_directories(tmp / "folder");
  WriteFileAtomic(tmp / "target.txt", "target");
  fs::create_symlink(tmp / "target.txt", tmp / "link");
  for (const char* name : {"pipe", "folder", "link"}) {
    try {
      WriteFileAtomic(tmp / name, "x");
      ADD_FAILURE() << name << " was written over";
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
    EXPECT_THROW(AtomicFile{tmp / name}, UserError) << name;
  }
  struct stat st;
  ASSERT_EQ(::lstat((tmp / "pipe").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_TRUE(fs::is_symlink(tmp / "link"));
  EXPECT_EQ(ReadFileToString(tmp / "target.txt"), "target");
  for (const auto& entry : fs::directory_iterator(tmp.path())) {  // no temporaries left
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

// Issue 17.4: temporaries of dead processes go on the first write into their folder.
TEST(File, StaleTemporariesOfDeadProcessesAreRemoved) {
  TempDir tmp;
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  ASSERT_GT(dead, 0);
  waitpid(dead, nullptr, 0);
  const std::string stale = fmt::format(".checkpoint.tmp{}.7.bin", dead);
  const std::string live = fmt::format(".checkpoint.tmp{}.7.bin", getppid());
  const std::string other = ".notes.tmp.txt";  // not a temporary name
  for (const std::string& name : {stale, live, other}) {
    std::ofstream(tmp / name) << "partial";
  }
  EXPECT_EQ(RemoveStaleTemporaries(tmp.path()), 1);
  EXPECT_FALSE(fs::exists(tmp / stale));
  EXPECT_TRUE(fs::exists(tmp / live));
  EXPECT_TRUE(fs::exists(tmp / other));
  EXPECT_TRUE(ProcessIsAlive(getpid()));
  EXPECT_FALSE(ProcessIsAlive(dead));
}

// Issue 17.10: a folder below a file is a clear error naming the file.
TEST(File, CreateDirectoriesBelowAFileNamesTheFile) {
  TempDir tmp;
  WriteFileAtomic(tmp / "notes.txt", "x");
  try {
    CreateDirectories(tmp / "notes.txt/maps/deeper", "maps folder");
    ADD_FAILURE() << "no error";
  } catch (const UserError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("notes.txt is not a folder"), std::string::npos) << what;
    EXPECT_NE(what.find("maps folder"), std::string::npos) << what;
  }
  CreateDirectories(tmp / "a/b", "output folder");
  EXPECT_TRUE(fs::is_directory(tmp / "a/b"));
}

// Issue 17.14: one owner at a time; a dead owner's lock is taken over.
TEST(DirectoryLockTest, SecondLockIsRefusedAndADeadOwnersLockIsTakenOver) {
  TempDir tmp;
  {
    DirectoryLock lock(tmp / "project", "project");
    EXPECT_TRUE(fs::exists(tmp / "project/.lock"));
    const std::string content = ReadFileToString(tmp / "project/.lock");
    EXPECT_NE(content.find(fmt::format("pid {} host ", getpid())), std::string::npos) << content;
    // Another live process holds it: write its PID (the parent of this test) into the file.
    char host[256] = {};
    gethostname(host, sizeof(host) - 1);
    WriteFileAtomic(tmp / "project/.lock", fmt::format("pid {} host {}\n", getppid(), host));
    try {
      DirectoryLock second(tmp / "project", "project");
      ADD_FAILURE() << "taken twice";
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find(fmt::format("process {}", getppid())), std::string::npos)
          << e.what();
    }
  }
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  char host[256] = {};
  gethostname(host, sizeof(host) - 1);
  WriteFileAtomic(tmp / "project/.lock", fmt::format("pid {} host {}\n", dead, host));
  {
    DirectoryLock taken(tmp / "project", "project");
    EXPECT_NE(ReadFileToString(tmp / "project/.lock").find(fmt::format("pid {} ", getpid())),
              std::string::npos);
  }
  EXPECT_FALSE(fs::exists(tmp / "project/.lock"));
}

// Issue 17.8 and 17.16: a number beyond a double and a duplicate key are errors naming the file.
TEST(Json, OverflowAndDuplicateKeysNameTheFile) {
  TempDir tmp;
  WriteFileAtomic(tmp / "big.json", R"({"a": [1, 2, 1e999]})");
  try {
    ReadJsonFile(tmp / "big.json");
    ADD_FAILURE() << "no error";
  } catch (const UserError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("big.json"), std::string::npos) << what;
    EXPECT_NE(what.find("1e999"), std::string::npos) << what;
  }
  WriteFileAtomic(tmp / "dup.json", R"({"fl_x": 500, "inner": {"k": 1, "k": 2}})");
  try {
    ReadJsonFile(tmp / "dup.json");
    ADD_FAILURE() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("duplicate key \"k\""), std::string::npos) << e.what();
  }
  WriteFileAtomic(tmp / "same_key_two_objects.json", R"({"a": {"k": 1}, "b": {"k": 2}})");
  EXPECT_NO_THROW(ReadJsonFile(tmp / "same_key_two_objects.json"));
}

}  // namespace
}  // namespace plantnerf

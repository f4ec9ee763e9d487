// The bad-input corpus of issue 17 as a table: every case is a `plantnerf` command line, the exit
// code it must end with, words its message must contain, and files whose bytes must not change.
// One fixture (a tiny trained sphere project, residual files and a calibration store, hostile
// files) is built once for the whole table. Cases that need a signal, a second process or a kill
// are the TESTs after the table. Each case fails on the code before issue 17 (a wrong exit code,
// a message without the words, or a changed file).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/types.h>

#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <regex>
#include <memory>
#include <string>
#include <vector>

#include "core/conformal/residual_file.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "core/util/rng.h"
#include "tests/app/run_helpers.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::CommandResult;
using testing::RunPlantnerf;

// One hostile input.
struct HostileCase {
  std::string issue;                   // "17.1 a pipe as -o": the issue's case number and name
  std::string args;                    // plantnerf arguments; {D} = the fixture folder
  int exit_code;                       // expected exit status
  std::vector<std::string> words;      // each must occur in the output ({D} expanded)
  std::vector<std::string> untouched;  // files below {D} whose bytes must not change
  std::function<void(const fs::path&)> check = nullptr;  // an extra check after the run
};

std::string Expand(std::string text, const fs::path& d) {
  for (size_t p = text.find("{D}"); p != std::string::npos; p = text.find("{D}")) {
    text.replace(p, 3, d.string());
  }
  return text;
}

// A plant folder with maps/residuals.bin of `rays` rays.
void WriteResidualPlant(const fs::path& dir, Rng* rng, int rays = 400) {
  std::vector<float> pred, truth, u_al, u_ep;
  for (int j = 0; j < rays; ++j) {
    const double ua = std::exp(rng->Uniform(-7.0, -3.0)), ue = std::exp(rng->Uniform(-8.0, -4.0));
    for (int c = 0; c < 3; ++c) {
      pred.push_back(0.5f);
      truth.push_back(static_cast<float>(0.5 + std::sqrt(ua + ue) * rng->Normal()));
    }
    u_al.push_back(static_cast<float>(ua));
    u_ep.push_back(static_cast<float>(ue));
  }
  conformal::WriteResidualFile(conformal::ResidualFilePath(dir), pred, truth, u_al, u_ep);
}

// A PNG whose header declares `width`×`height` and whose data is a few bytes: the header is all a
// decoder needs to allocate width × height pixels.
std::string PngDeclaring(uint32_t width, uint32_t height) {
  auto be32 = [](uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                       static_cast<char>(v >> 8), static_cast<char>(v)};
  };
  auto crc32 = [](const std::string& bytes) {
    uint32_t crc = 0xFFFFFFFFu;
    for (unsigned char b : bytes) {
      crc ^= b;
      for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return crc ^ 0xFFFFFFFFu;
  };
  auto chunk = [&](const std::string& type, const std::string& data) {
    return be32(static_cast<uint32_t>(data.size())) + type + data + be32(crc32(type + data));
  };
  const std::string ihdr = be32(width) + be32(height) + std::string{8, 2, 0, 0, 0};  // 8-bit RGB
  const std::string idat = {0x78, 0x01, 0x01, 0x00, 0x00, static_cast<char>(0xFF),
                            static_cast<char>(0xFF)};
  return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) + chunk("IDAT", idat) +
         chunk("IEND", "");
}

// The fixture of the table, built once.
class HostileInputs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const fs::path d = dir_->path();
    testing::run::MakeSphereDataset(d / "scene", 10);
    testing::run::MakeSphereDataset(d / "scene2", 10);
    const fs::path tiny = testing::run::WriteTinyPreset(d);
    const auto train = [&](const std::string& scene, const std::string& out) {
      const CommandResult r = RunPlantnerf(fmt::format("train {0}/{1} -o {0}/{2} --preset {3} "
                                                       "--iters 20 --threads 2 -q",
                                                       d.string(), scene, out, tiny.string()));
      ASSERT_EQ(r.exit_code, 0) << r.output;
    };
    train("scene", "trained");
    train("scene", "diverge_proj");
    train("scene2", "other");
    Rng rng(testing::kTestSeed);
    for (const char* p : {"cal1", "cal2", "test1"}) WriteResidualPlant(d / p, &rng);
    const CommandResult cal = RunPlantnerf(
        fmt::format("calibrate --plants {0}/cal1 {0}/cal2 -o {0}/cal -q", d.string()));
    ASSERT_EQ(cal.exit_code, 0) << cal.output;

    // Hostile files.
    ASSERT_EQ(::mkfifo((d / "fifo.json").c_str(), 0644), 0) << std::strerror(errno);
    fs::create_directories(d / "a_folder.json");
    WriteFileAtomic(d / "notes.txt", "not a folder\n");
    // 17.8: a number that overflows a double, in a dataset, a preset, a manifest, a project.json.
    fs::copy(d / "scene", d / "overflow", fs::copy_options::recursive);
    std::string transforms = ReadFileToString(d / "overflow/transforms.json");
    const size_t brace = transforms.find('{');
    transforms.insert(brace + 1, "\"aabb_scale\": 1e999, ");
    WriteFileAtomic(d / "overflow/transforms.json", transforms);
    WriteFileAtomic(d / "overflow_preset.json",
                    R"({"parent": "fast", "training": {"learning_rate": 1e999}})");
    WriteFileAtomic(d / "overflow_batch/manifest.json",
                    R"({"name": "x", "defaults": {"iters": 1e999}, "plants": []})");
    WriteFileAtomic(d / "overflow_project/project.json",
                    R"({"format": "plantnerf project 1", "stages": {}, "x": 1e999})");
    WriteFileAtomic(d / "future_project/project.json",
                    R"({"format": "plantnerf project 9", "stages": {}})");
    // 17.16: datasets that used to pass: cx = 1e308, aabb_scale -5, a duplicate key, a NUL byte.
    const std::string good = ReadFileToString(d / "scene/transforms.json");
    const auto variant = [&](const std::string& name, const std::string& text) {
      fs::copy(d / "scene", d / name, fs::copy_options::recursive);
      WriteFileAtomic(d / name / "transforms.json", text);
    };
    variant("cx_huge", std::regex_replace(good, std::regex(R"("cx": [-0-9.eE+]+)"), R"("cx": 1e308)"));
    variant("aabb_negative", "{\"aabb_scale\": -5, " + good.substr(good.find('{') + 1));
    const size_t fl = good.find("\"fl_x\"");
    ASSERT_NE(fl, std::string::npos) << good;
    variant("duplicate_key", good.substr(0, fl) + "\"fl_x\": 1.0, " + good.substr(fl));
    const size_t fp = good.find("\"file_path\": \"");
    ASSERT_NE(fp, std::string::npos) << good;
    variant("nul_byte", good.substr(0, fp + 14) + "\\u0000" + good.substr(fp + 14));
    // 17.9: a version-1 residual file declaring 2^59 + 10 rays.
    std::string residual = "PNRESID1";
    const uint32_t version = 1, floats = 8;
    const uint64_t n = (uint64_t{1} << 59) + 10;
    residual.append(reinterpret_cast<const char*>(&version), 4);
    residual.append(reinterpret_cast<const char*>(&floats), 4);
    residual.append(reinterpret_cast<const char*>(&n), 8);
    residual.append(64, '\0');
    WriteFileAtomic(d / "bigres/maps/residuals.bin", residual);
    // 17.11: a dataset whose first image declares 20000×20000.
    fs::copy(d / "scene", d / "bomb", fs::copy_options::recursive);
    WriteFileAtomic(d / "bomb/images/view_00.png", PngDeclaring(20000, 20000));
    // 17.2: a preset that diverges at once; 17.18: a preset with a negative learning rate.
    WriteFileAtomic(d / "diverge.json",
                    fmt::format(R"({{"parent": "{}", "training": {{"learning_rate": 1e30,
                                "max_rollbacks": 1}}}})", tiny.string()));
    WriteFileAtomic(d / "neglr.json",
                    fmt::format(R"({{"parent": "{}", "training": {{"learning_rate": -1}}}})",
                                tiny.string()));
    // 17.18: a manifest whose plant has a two-value background.
    WriteFileAtomic(d / "bg_batch/manifest.json",
                    fmt::format(R"({{"name": "bg", "defaults": {{"preset": "{}", "iters": 10}},
                                "plants": [{{"name": "leafy", "input": "{}", "role": "train",
                                             "background": [1, 2]}}]}})",
                                tiny.string(), (d / "scene").string()));
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static testing::TempDir* dir_;
};
testing::TempDir* HostileInputs::dir_ = nullptr;

std::string Sample() {
  return (fs::path(PLANTNERF_RESOURCE_DIR) / "samples/tiny-orbit").string();
}

std::vector<HostileCase> Cases() {
  const std::string s = Sample();
  const std::string trained_model[] = {"trained/model/checkpoint.bin", "trained/model/config.json"};
  auto still_fifo = [](const fs::path& d) {
    struct stat st;
    ASSERT_EQ(::lstat((d / "fifo.json").c_str(), &st), 0);
    EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the pipe was replaced";
  };
  auto no_running_batch = [](const fs::path& d) {
    // Refused while the manifest is read (the background's rule is checked there): no batch
    // record was started at all.
    if (!fs::exists(d / "bg_batch/batch.json")) return;
    const Json batch = ReadJsonFile(d / "bg_batch/batch.json");
    // Failed, or finished with the bad plant listed (the batch keeps going by default): never
    // "running" after the command has exited.
    const std::string status = batch.value("status", "");
    EXPECT_TRUE(status == "failed" || status == "done with failures") << batch.dump();
  };
  return {
      // Data loss.
      {"17.1 a pipe as -o", "coverage --cal {D}/cal --plants {D}/test1 -o {D}/fifo.json", 1,
       {"fifo.json", "pipe", "untouched"}, {}, still_fifo},
      {"17.1 a folder as -o", "coverage --cal {D}/cal --plants {D}/test1 -o {D}/a_folder.json", 1,
       {"a_folder.json", "a folder"}, {}},
      {"17.2 a diverged run keeps the model",
       "train {D}/scene -o {D}/diverge_proj --preset {D}/diverge.json --iters 5 --threads 2", 1,
       {"diverged", "previous model is kept"},
       {"diverge_proj/model/checkpoint.bin", "diverge_proj/model/config.json",
        "diverge_proj/model/train_summary.json"},
       [](const fs::path& d) { EXPECT_FALSE(fs::exists(d / "diverge_proj/model/checkpoint.prev.bin")); }},
      // Hangs: bounded counts.
      {"17.6 --threads 10000", "--threads 10000 info " + s, 1, {"--threads", "10000", "out of range"}, {}},
      {"17.7 uncertainty --K 1000", "uncertainty {D}/trained --K 1000", 1, {"--K", "1000", "256"},
       {trained_model[0]}},
      {"17.7 guide --size 5000", "guide {D}/trained --size 5000", 1, {"--size", "5000", "2048"}, {}},
      {"17.7 mesh --resolution 5000", "mesh {D}/trained --resolution 5000", 1,
       {"--resolution", "5000", "1024"}, {}},
      {"17.7 eval --resamples 2000000000", "eval {D} -o {D}/ev --resamples 2000000000", 1,
       {"--resamples", "2000000000", "1000000"}, {}},
      // Exit 3 on user input.
      {"17.8 1e999 in transforms.json", "info {D}/overflow", 1, {"transforms.json", "1e999"}, {}},
      {"17.8 1e999 in a preset", "train {D}/scene -o {D}/p8 --preset {D}/overflow_preset.json", 1,
       {"overflow_preset.json", "1e999"}, {}},
      {"17.8 1e999 in a manifest", "batch {D}/overflow_batch/manifest.json", 1,
       {"manifest.json", "1e999"}, {"overflow_batch/manifest.json"}},
      {"17.8 1e999 in project.json",
       "run {D}/scene -o {D}/overflow_project --to train --iters 5 --preset {D}/tiny.json", 1,
       {"project.json", "1e999"}, {"overflow_project/project.json"}},
      {"17.9 residual count overflow", "coverage --cal {D}/cal --plants {D}/bigres", 1,
       {"residuals.bin", "wrong size", "576460752303423498"}, {}},
      {"17.10 run -o a file", "run {D}/scene -o {D}/notes.txt --to train --iters 5", 1,
       {"notes.txt", "not a folder"}, {"notes.txt"}},
      {"17.10 uncertainty -o a file", "uncertainty {D}/trained --K 2 -o {D}/notes.txt/maps", 1,
       {"notes.txt", "not a folder"}, {"notes.txt"}},
      {"17.10 batch -o a file", "batch {D}/bg_batch/manifest.json -o {D}/notes.txt", 1,
       {"notes.txt", "not a folder"}, {"notes.txt"}},
      {"17.11 image bomb (info)", "info {D}/bomb", 1,
       {"view_00.png", "20000x20000", "megapixels", "--max-image-pixels"}, {}},
      {"17.11 image bomb (train)", "train {D}/bomb -o {D}/p11 --iters 5", 1,
       {"view_00.png", "megapixels", "--max-image-pixels"}, {}},
      // Accepted silently, but wrong.
      {"17.12 --iters 0", "train {D}/scene -o {D}/p12 --iters 0", 1, {"--iters", "0", "out of range"}, {}},
      {"17.12 --lr nan", "train {D}/scene -o {D}/p12 --lr nan", 1, {"--lr", "nan"}, {}},
      {"17.12 --lr -1", "train {D}/scene -o {D}/p12 --lr -1", 1, {"--lr", "-1", "out of range"}, {}},
      {"17.12 --batch 0", "train {D}/scene -o {D}/p12 --batch 0", 1, {"--batch", "0", "out of range"}, {}},
      {"17.12 --batch -1", "train {D}/scene -o {D}/p12 --batch -1", 1, {"--batch", "-1"}, {}},
      {"17.12 --downscale 1000", "train {D}/scene -o {D}/p12 --downscale 1000", 1,
       {"--downscale", "1000", "64"}, {}},
      {"17.13 --checkpoint of another dataset",
       "render {D}/trained --checkpoint {D}/other/model/checkpoint.bin --view 0", 1,
       {"another dataset", "scene2", "checkpoint.bin"}, {}},
      {"17.15 info to a full stdout", "info " + s + " > /dev/full", 1, {"stdout", "write failed"}, {}},
      {"17.15 --json info to a full stdout", "--json info " + s + " > /dev/full", 1, {"stdout"}, {}},
      {"17.15 coverage to a full stdout", "coverage --cal {D}/cal --plants {D}/test1 > /dev/full", 1,
       {"stdout"}, {}},
      {"17.16 calibrate --plants p p", "calibrate --plants {D}/cal1 {D}/cal1 -o {D}/cal16", 1,
       {"--plants", "twice", "cal1"}, {}},
      {"17.16 cx = 1e308", "info {D}/cx_huge", 1, {"cx", "1e+308", "outside the image"}, {}},
      {"17.16 aabb_scale -5", "info {D}/aabb_negative", 1, {"aabb_scale", "-5", "> 0"}, {}},
      {"17.16 a duplicate fl_x", "info {D}/duplicate_key", 1,
       {"transforms.json", "duplicate key", "fl_x"}, {}},
      {"17.16 a NUL byte in file_path", "info {D}/nul_byte", 1, {"file_path", "NUL"}, {}},
      {"17.16 mesh --units parsec", "mesh {D}/trained --units parsec", 1, {"--units", "parsec", "mm"}, {}},
      {"17.16 project.json of format 9",
       "run {D}/scene -o {D}/future_project --to train --iters 5 --preset {D}/tiny.json", 1,
       {"project.json", "plantnerf project 9", "unsupported"}, {"future_project/project.json"}},
      {"17.16 eval --folds 1000", "eval {D} -o {D}/ev --folds 1000", 1, {"--folds", "1000", "100"}, {}},
      // Unclear messages.
      {"17.17 --downscale 0", "train {D}/scene -o {D}/p17 --downscale 0", 1, {"--downscale", "0", "64"}, {}},
      {"17.17 --threads -1", "--threads -1 info " + s, 1, {"--threads", "-1", "out of range"}, {}},
      {"17.17 unknown command", "bogus", 2, {"bogus", "unknown command"}, {}},
      {"17.18 render --view -1", "render {D}/trained --view -1", 1, {"--view", "-1"}, {}},
      {"17.18 negative learning rate in a preset", "train {D}/scene -o {D}/p18 --preset {D}/neglr.json",
       1, {"neglr.json", "learning_rate", "-1"}, {}},
      {"17.18 manifest background [1, 2]", "batch {D}/bg_batch/manifest.json --threads 2", 1,
       {"bg_batch/manifest.json", "leafy", "background"}, {}, no_running_batch},
  };
}

TEST_F(HostileInputs, EveryCaseExitsCleanlyNamesTheProblemAndLosesNothing) {
  const fs::path d = dir_->path();
  for (const HostileCase& c : Cases()) {
    SCOPED_TRACE(c.issue);
    std::map<std::string, std::string> before;
    for (const std::string& f : c.untouched) {
      ASSERT_TRUE(fs::is_regular_file(d / f)) << f;
      before[f] = ReadFileToString(d / f);
    }
    const auto t0 = std::chrono::steady_clock::now();
    // In braces, so that a case's own redirection of stdout keeps stderr in the captured output.
    const CommandResult r = testing::RunCommand("{ " + testing::PlantnerfBinary().string() + " " +
                                                Expand(c.args, d) + "; }");
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    for (const std::string& w : c.words) {
      EXPECT_NE(r.output.find(Expand(w, d)), std::string::npos) << "missing \"" << w << "\"\n" << r.output;
    }
    EXPECT_EQ(r.output.find("1797693134862315"), std::string::npos) << "300-digit range\n" << r.output;
    EXPECT_EQ(r.output.find("json.exception"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
    EXPECT_LT(seconds, 60) << "took " << seconds << " s";
    for (const std::string& f : c.untouched) {
      EXPECT_EQ(ReadFileToString(d / f), before[f]) << f << " was changed";
      for (const auto& entry : fs::directory_iterator((d / f).parent_path())) {
        EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos)
            << "temporary left: " << entry.path();
      }
    }
    if (c.check) c.check(d);
  }
}

// 17.4: temporaries of a killed writer (dead PID) are removed by the next write into the folder;
// those of a live process are kept.
TEST_F(HostileInputs, StaleTemporariesOfDeadProcessesAreRemoved) {
  const fs::path d = dir_->path();
  fs::copy(d / "trained", d / "stale", fs::copy_options::recursive);
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  ASSERT_GT(dead, 0);
  waitpid(dead, nullptr, 0);
  const fs::path stale = d / "stale/model" / fmt::format(".checkpoint.tmp{}.0.bin", dead);
  const fs::path live = d / "stale/model" / fmt::format(".checkpoint.tmp{}.3.bin", getpid());
  WriteFileAtomic(stale, std::string(1000, 'x'));  // (written by this process, under that name)
  WriteFileAtomic(live, std::string(1000, 'y'));
  const CommandResult r = RunPlantnerf(fmt::format(
      "train {0}/scene -o {0}/stale --preset {0}/tiny.json --iters 10 --threads 2 -q", d.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(stale)) << "stale temporary of dead PID " << dead << " left";
  EXPECT_TRUE(fs::exists(live)) << "a live process's temporary was removed";
}

// 17.5: a run killed before its first checkpoint leaves config.json describing the checkpoint
// beside it (the previous run's), not the run that never checkpointed.
TEST_F(HostileInputs, KilledBeforeTheFirstCheckpointLeavesConfigAndCheckpointTogether) {
  const fs::path d = dir_->path();
  fs::copy(d / "trained", d / "killed", fs::copy_options::recursive);
  WriteFileAtomic(d / "slow_checkpoints.json",
                  fmt::format(R"({{"parent": "{}", "training": {{"checkpoint_interval": 1000000,
                              "learning_rate": 0.02}}}})", (d / "tiny.json").string()));
  const std::string config = ReadFileToString(d / "killed/model/config.json");
  const std::string checkpoint = ReadFileToString(d / "killed/model/checkpoint.bin");
  {
    testing::run::Child child(fmt::format("train {0}/scene -o {0}/killed --preset "
                                          "{0}/slow_checkpoints.json --iters 1000000 --threads 2",
                                          d.string()),
                              d / "killed.log");
    const auto t0 = std::chrono::steady_clock::now();
    while (child.Log().find("training ") == std::string::npos && child.Running() &&
           std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_NE(child.Log().find("training "), std::string::npos) << child.Log();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    child.Signal(SIGKILL);
    EXPECT_EQ(child.Wait(), 128 + SIGKILL);
  }
  EXPECT_EQ(ReadFileToString(d / "killed/model/config.json"), config);
  EXPECT_EQ(ReadFileToString(d / "killed/model/checkpoint.bin"), checkpoint);
}

// 17.7: Ctrl-C ends the stages outside training at once (they used to run on and exit 0).
TEST_F(HostileInputs, SigintEndsLongStagesAtOnce) {
  const fs::path d = dir_->path();
  for (const std::string args : {"uncertainty {D}/trained --K 256 --all -o {D}/int_maps",
                                 "guide {D}/trained --size 512 --passes 50",
                                 "mesh {D}/trained --resolution 256 --passes 64"}) {
    SCOPED_TRACE(args);
    testing::run::Child child(Expand(args, d), d / "sigint.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // well into the work
    ASSERT_TRUE(child.Running()) << child.Log();
    const auto t0 = std::chrono::steady_clock::now();
    child.Signal(SIGINT);
    EXPECT_EQ(child.Wait(), 130) << child.Log();
    // At once (the handler exits); the bound leaves room for a loaded machine's scheduling.
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  }
}

// 17.14: a second run on a project that a live run holds is refused with the owner named; a lock
// left by a dead process is taken over.
TEST_F(HostileInputs, SecondRunOnALockedProjectIsRefused) {
  const fs::path d = dir_->path();
  const auto args_with_budget = [&](const std::string& budget) {
    return fmt::format("run {0}/scene -o {0}/locked --preset {0}/tiny.json --to train "
                       "--iters 1000000 --time-budget {1} --threads 2", d.string(), budget);
  };
  const std::string args = args_with_budget("20s");
  {
    testing::run::Child first(args, d / "first.log");
    ASSERT_TRUE(testing::run::WaitForFile(&first, d / "locked/model/checkpoint.bin")) << first.Log();
    const CommandResult second = RunPlantnerf(args);
    EXPECT_EQ(second.exit_code, 1) << second.output;
    EXPECT_NE(second.output.find("in use by another run"), std::string::npos) << second.output;
    EXPECT_NE(second.output.find(".lock"), std::string::npos) << second.output;
    first.Signal(SIGKILL);
    first.Wait();
  }
  ASSERT_TRUE(fs::exists(d / "locked/.lock"));  // left by the killed run, its PID now dead
  const CommandResult after = RunPlantnerf(args_with_budget("1s"));
  EXPECT_EQ(after.exit_code, 0) << after.output;
  EXPECT_FALSE(fs::exists(d / "locked/.lock"));
}

}  // namespace
}  // namespace plantnerf

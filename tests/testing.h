// Shared test helpers: a fixed-seed environment, temporary folders, the shared data sets, and
// running the CLI binary.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace plantnerf::testing {

// Seed every test uses for its Rng unless it has a reason not to (also gtest's --gtest_random_seed).
constexpr uint64_t kTestSeed = 20261214;

// ../shared/data (from $PLANTNERF_SHARED_DATA, set by ctest), or nullopt if it is not there.
std::optional<std::filesystem::path> SharedDataDir();

// Path of a data set under shared/data; GTEST_SKIPs the calling test when shared data is absent
// (a fresh user has none; CI has it).
#define PLANTNERF_SHARED_DATA_OR_SKIP(var, name)                                   \
  std::filesystem::path var;                                                       \
  do {                                                                             \
    auto pn_dir_ = ::plantnerf::testing::SharedDataDir();                          \
    if (!pn_dir_ || !std::filesystem::exists(*pn_dir_ / (name))) {                 \
      GTEST_SKIP() << "shared data set " << (name) << " not available";            \
    }                                                                              \
    var = *pn_dir_ / (name);                                                       \
  } while (0)

// A fresh folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  // The folder.
  const std::filesystem::path& path() const { return path_; }
  // path() / name.
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The result of running a command.
struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr interleaved
};

// Runs a shell command line, capturing output.
CommandResult RunCommand(const std::string& command_line);

// Path of the built `plantnerf` CLI ($PLANTNERF_BIN_DIR/plantnerf).
std::filesystem::path PlantnerfBinary();

// Runs `plantnerf <args>`.
CommandResult RunPlantnerf(const std::string& args);

// Every file below `dir`, as paths relative to it, sorted (to assert "no partial output").
std::vector<std::string> ListFiles(const std::filesystem::path& dir);

}  // namespace plantnerf::testing

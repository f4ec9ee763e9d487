#include "tests/testing.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

namespace plantnerf::testing {
namespace fs = std::filesystem;

std::optional<fs::path> SharedDataDir() {
  if (const char* env = std::getenv("PLANTNERF_SHARED_DATA")) {
    if (fs::is_directory(env)) return fs::path(env);
  }
  return std::nullopt;
}

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? fmt::format("{}_{}", info->test_suite_name(), info->name()) : "test";
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  path_ = fs::temp_directory_path() /
          fmt::format("plantnerf_{}_{}_{}", name, getpid(), counter++);
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  if (!std::getenv("PLANTNERF_KEEP_TEST_FILES")) fs::remove_all(path_, ec);
}

CommandResult RunCommand(const std::string& command_line) {
  CommandResult result;
  FILE* pipe = popen((command_line + " 2>&1").c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

fs::path PlantnerfBinary() {
  const char* dir = std::getenv("PLANTNERF_BIN_DIR");
  return fs::path(dir ? dir : ".") / "plantnerf";
}

CommandResult RunPlantnerf(const std::string& args) {
  return RunCommand(PlantnerfBinary().string() + " " + args);
}

std::vector<std::string> ListFiles(const fs::path& dir) {
  std::vector<std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), dir).string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace plantnerf::testing

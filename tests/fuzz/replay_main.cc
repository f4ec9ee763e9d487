// fuzz_replay: runs fuzz targets over saved inputs without libFuzzer, so the committed seeds and
// every crash ever found stay regression tests of the ordinary build (ctest fuzz/replay_<name>).
//
//   fuzz_replay <target>                 # its seeds and regressions (tests/fuzz/{corpus,regressions}/<target>)
//   fuzz_replay <target> FILE|DIR...     # the given inputs (e.g. a crash file from scripts/fuzz)
//   fuzz_replay --list                   # the target names
//
// Prints one line per input (with the message when the reader rejected it); exits 0 when every input is handled (read, or rejected with a
// UserError), 1 when one escapes with another exception (the message names the input), 2 on
// usage errors or when the target has no inputs at all.
#include <algorithm>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_targets.h"

namespace fs = std::filesystem;
using plantnerf::fuzz::FuzzTarget;
using plantnerf::fuzz::kFuzzTargets;

namespace {

// Files of `path` (itself, or the regular files below it, sorted).
std::vector<fs::path> InputsOf(const fs::path& path) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return {path};
  if (!fs::is_directory(path, ec)) return files;
  for (const auto& entry : fs::recursive_directory_iterator(path, ec)) {
    if (entry.is_regular_file() && entry.path().filename() != "README.md") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "--list") == 0) {
    for (const FuzzTarget& t : kFuzzTargets) std::cout << t.name << "\n";
    return 0;
  }
  if (argc < 2) {
    std::cerr << "usage: fuzz_replay <target> [FILE|DIR...] | --list\n";
    return 2;
  }
  const auto target = std::find_if(std::begin(kFuzzTargets), std::end(kFuzzTargets),
                                   [&](const FuzzTarget& t) { return t.name == std::string(argv[1]); });
  if (target == std::end(kFuzzTargets)) {
    std::cerr << "fuzz_replay: unknown target \"" << argv[1] << "\" (fuzz_replay --list)\n";
    return 2;
  }
  std::vector<fs::path> roots;
  for (int i = 2; i < argc; ++i) roots.emplace_back(argv[i]);
  if (roots.empty()) {
    const fs::path dir = PLANTNERF_FUZZ_DIR;
    roots = {dir / "corpus" / target->name, dir / "regressions" / target->name};
  }
  std::vector<fs::path> inputs;
  for (const fs::path& root : roots) {
    for (const fs::path& f : InputsOf(root)) inputs.push_back(f);
  }
  if (inputs.empty()) {
    std::cerr << "fuzz_replay: no inputs for " << target->name << "\n";
    return 2;
  }
  int failures = 0;
  for (const fs::path& input : inputs) {
    const std::string bytes = ReadAll(input);
    try {
      const int64_t rejected = plantnerf::fuzz::RejectedInputs();
      const int64_t known = plantnerf::fuzz::KnownIssueHits();
      target->function(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
      std::cout << "ok      " << input.string();
      if (plantnerf::fuzz::KnownIssueHits() > known) std::cout << " (a known issue)";
      if (plantnerf::fuzz::RejectedInputs() > rejected) {
        std::cout << " (rejected: " << plantnerf::fuzz::LastRejection() << ")";
      }
      std::cout << "\n";
    } catch (const std::exception& e) {
      ++failures;
      std::cout << "FAILED  " << input.string() << ": " << e.what() << "\n";
    }
  }
  std::cout << target->name << ": " << inputs.size() << " inputs, " << failures << " failed\n";
  return failures == 0 ? 0 : 1;
}

#include "tests/fuzz/fuzz_support.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <system_error>

#include "core/util/check.h"
#include "core/util/logging.h"

namespace plantnerf::fuzz {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kHeader = "=== ";
constexpr size_t kMaxSections = 16;
constexpr int kMaxDepth = 3;

bool IsNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '.' || c == '-';
}

// Removes the scratch folders of this process at exit.
struct ScratchRegistry {
  std::map<std::string, fs::path> dirs;
  ~ScratchRegistry() {
    std::error_code ec;
    for (const auto& [tag, dir] : dirs) fs::remove_all(dir, ec);
  }
};

ScratchRegistry& Registry() {
  static ScratchRegistry registry;
  return registry;
}

}  // namespace

bool IsSafeSectionName(const std::string& name) {
  if (name.empty() || name.size() > 96 || name.front() == '/' || name.back() == '/') return false;
  int depth = 1;
  size_t part_start = 0;
  for (size_t i = 0; i <= name.size(); ++i) {
    if (i == name.size() || name[i] == '/') {
      const std::string_view part(name.data() + part_start, i - part_start);
      if (part.empty() || part == "." || part == "..") return false;
      part_start = i + 1;
      if (i < name.size() && ++depth > kMaxDepth) return false;
    } else if (!IsNameChar(name[i])) {
      return false;
    }
  }
  return true;
}

std::vector<Section> SplitSections(std::string_view data, const std::string& primary) {
  std::vector<Section> sections;
  // Header positions: at 0, or after a '\n'.
  std::vector<size_t> headers;
  if (data.substr(0, kHeader.size()) == kHeader) headers.push_back(0);
  for (size_t pos = data.find("\n=== "); pos != std::string_view::npos;
       pos = data.find("\n=== ", pos + 1)) {
    headers.push_back(pos + 1);
  }
  const size_t first = headers.empty() ? data.size() : headers.front();
  // The primary part ends at the separator's newline (not part of the content).
  const size_t primary_end = headers.empty() || first == 0 ? first : first - 1;
  if (!primary.empty() && (primary_end > 0 || headers.empty())) {
    sections.push_back({primary, std::string(data.substr(0, primary_end))});
  }
  for (size_t h = 0; h < headers.size() && sections.size() < kMaxSections; ++h) {
    const size_t start = headers[h] + kHeader.size();
    const size_t line_end = std::min(data.find('\n', start), data.size());
    const size_t next = h + 1 < headers.size() ? headers[h + 1] - 1 : data.size();
    Section s;
    s.name = std::string(data.substr(start, line_end - start));
    if (line_end < next) s.content = std::string(data.substr(line_end + 1, next - line_end - 1));
    sections.push_back(std::move(s));
  }
  return sections;
}

std::string JoinSections(const std::vector<Section>& sections) {
  std::string out;
  for (size_t i = 0; i < sections.size(); ++i) {
    if (i > 0) out += '\n';
    out += std::string(kHeader) + sections[i].name + '\n' + sections[i].content;
  }
  return out;
}

const fs::path& ScratchDir(const std::string& tag) {
  ScratchRegistry& registry = Registry();
  auto it = registry.dirs.find(tag);
  if (it != registry.dirs.end()) return it->second;
  const char* env = std::getenv("TMPDIR");
  const fs::path base = env && *env ? fs::path(env) : fs::path("/tmp");
  const fs::path dir = base / ("plantnerf-fuzz-" + std::to_string(::getpid()) + "-" + tag);
  ResetDir(dir);
  return registry.dirs.emplace(tag, dir).first->second;
}

void ResetDir(const fs::path& dir) {
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
}

void WriteBytes(const fs::path& path, std::string_view bytes) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  THROW_CHECK_MSG(out.good(), "cannot write the fuzz input {}", path.string());
}

int WriteSections(const fs::path& dir, const std::vector<Section>& sections) {
  ResetDir(dir);
  int written = 0;
  for (const Section& s : sections) {
    if (!IsSafeSectionName(s.name)) continue;
    const fs::path path = dir / s.name;
    std::error_code ec;
    if (fs::is_directory(path, ec)) continue;  // "a" and "a/b" in one input: keep the folder
    if (path.has_parent_path() && fs::exists(path.parent_path(), ec) &&
        !fs::is_directory(path.parent_path(), ec)) {
      continue;  // "a/b" after "a": the parent is a file
    }
    WriteBytes(path, s.content);
    ++written;
  }
  return written;
}

const std::vector<KnownIssue>& KnownIssues() {
  // None: the two the fuzzers found before (1e999 in any JSON file, an overflowing header count
  // in residuals.bin / scores.bin) are fixed, and their inputs stay in regressions/.
  static const std::vector<KnownIssue> issues = {};
  return issues;
}

namespace {
int64_t known_issue_hits = 0;
int64_t rejected_inputs = 0;
std::string last_rejection;
}  // namespace

int64_t KnownIssueHits() { return known_issue_hits; }
int64_t RejectedInputs() { return rejected_inputs; }
const std::string& LastRejection() { return last_rejection; }

void RunReader(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const UserError& e) {
    // A clean rejection: the CLI prints it and exits 1.
    ++rejected_inputs;
    last_rejection = e.what();
  } catch (const std::exception& e) {
    const std::string what = e.what();
    for (const KnownIssue& k : KnownIssues()) {
      if (what.find(k.signature) != std::string::npos) {
        ++known_issue_hits;
        return;
      }
    }
    throw;
  }
}

void QuietLogs() {
  static const bool done = [] {
    SetLogSink([](LogLevel, const std::string&) {});
    return true;
  }();
  (void)done;
}

}  // namespace plantnerf::fuzz

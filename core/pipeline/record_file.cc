#include "core/pipeline/record_file.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <ctime>

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

constexpr uint64_t kFnvOffset = 1469598103934665603ull;
constexpr uint64_t kFnvPrime = 1099511628211ull;

uint64_t Fnv1a(uint64_t hash, std::string_view bytes) {
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= kFnvPrime;
  }
  return hash;
}

int64_t MtimeNs(const fs::path& path) {
  std::error_code ec;
  const auto t = fs::last_write_time(path, ec);
  if (ec) return 0;
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

fs::path Normal(const fs::path& path) { return fs::absolute(path).lexically_normal(); }

// True when `path` (absolute, normal) is `root` or lies below it.
bool Inside(const fs::path& path, const fs::path& root) {
  const fs::path rel = path.lexically_relative(root);
  return !rel.empty() && *rel.begin() != "..";
}

}  // namespace

std::string RecordPaths::Store(const fs::path& path) const {
  if (path.empty()) return "";
  const fs::path p = Normal(path);
  const fs::path base = root.empty() ? folder : root;
  if (folder.empty() || !Inside(p, base)) return p.string();
  std::string rel = p.lexically_relative(folder).generic_string();
  if (!rel.empty() && rel.back() == '/') rel.pop_back();
  return rel.empty() ? "." : rel;
}

Json RecordPaths::Relativize(const Json& j) const {
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    return !s.empty() && s.front() == '/' ? Json(Store(s)) : j;
  }
  if (j.is_array()) {
    Json out = Json::array();
    for (const Json& v : j) out.push_back(Relativize(v));
    return out;
  }
  if (j.is_object()) {
    Json out = Json::object();
    for (const auto& [key, value] : j.items()) out[key] = Relativize(value);
    return out;
  }
  return j;
}

bool SameFingerprint(const Json& a, const Json& b) {
  if (!a.is_object() || !b.is_object()) return false;
  Json x = a, y = b;
  x.erase("path");
  y.erase("path");
  return x == y;
}

Json FingerprintPath(const fs::path& path, const RecordPaths* paths) {
  std::error_code ec;
  Json j = {{"path", paths != nullptr ? paths->Store(path) : path.string()}};
  if (fs::is_regular_file(path, ec)) {
    const auto size = static_cast<int64_t>(fs::file_size(path, ec));
    j["kind"] = "file";
    j["files"] = 1;
    j["bytes"] = size;
    j["hash"] = fmt::format("{:016x}", Fnv1a(kFnvOffset, fmt::format("{}:{}", size, MtimeNs(path))));
    return j;
  }
  if (!fs::is_directory(path, ec)) {
    j["kind"] = "missing";
    return j;
  }
  std::vector<std::string> rows;
  int64_t bytes = 0;
  for (auto it = fs::recursive_directory_iterator(path, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const auto size = static_cast<int64_t>(it->file_size(ec));
    bytes += size;
    rows.push_back(fmt::format("{}:{}:{}", fs::relative(it->path(), path).generic_string(), size,
                               MtimeNs(it->path())));
  }
  std::sort(rows.begin(), rows.end());
  uint64_t hash = kFnvOffset;
  for (const auto& row : rows) hash = Fnv1a(Fnv1a(hash, row), "\n");
  j["kind"] = "folder";
  j["files"] = static_cast<int64_t>(rows.size());
  j["bytes"] = bytes;
  j["hash"] = fmt::format("{:016x}", hash);
  return j;
}

Json FingerprintPaths(const std::vector<fs::path>& paths, const RecordPaths* record_paths) {
  Json list = Json::array();
  for (const auto& p : paths) list.push_back(FingerprintPath(p, record_paths));
  return list;
}

std::string OptionsHash(const Json& options) {
  return fmt::format("{:016x}", Fnv1a(kFnvOffset, options.dump()));
}

std::string UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

RecordFile::RecordFile(fs::path path) : path_(std::move(path)) {
  paths_.folder = Normal(path_).parent_path();
  paths_.root = paths_.folder;
  json_ = Json::object();
  if (fs::exists(path_)) {
    json_ = ReadJsonFile(path_);
    if (!json_.is_object()) {
      throw UserError(path_.string(), "not a JSON object", DescribeJson(json_),
                      "a project record written by plantnerf run (delete it to start over)");
    }
  }
  if (!json_.contains("stages")) json_["stages"] = Json::object();
  if (!json_["stages"].is_object()) {
    throw UserError(path_.string() + ": stages", "not a JSON object", DescribeJson(json_["stages"]),
                    "an object of stage records (delete the file to start over)");
  }
}

void RecordFile::SetRoot(const fs::path& root) {
  paths_.root = root.empty() ? paths_.folder : Normal(root);
}

const Json* RecordFile::Stage(const std::string& stage) const {
  const Json& stages = json_.at("stages");
  const auto it = stages.find(stage);
  if (it == stages.end() || !it->is_object()) return nullptr;
  return &*it;
}

void RecordFile::SetStage(const std::string& stage, Json record) {
  json_["stages"][stage] = std::move(record);
}

void RecordFile::Save() const {
  Json out = json_;
  out["updated"] = UtcNow();
  WriteJsonFile(path_, out);
}

}  // namespace plantnerf::pipeline

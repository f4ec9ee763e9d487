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

}  // namespace

Json FingerprintPath(const fs::path& path) {
  std::error_code ec;
  Json j = {{"path", path.string()}};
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

Json FingerprintPaths(const std::vector<fs::path>& paths) {
  Json list = Json::array();
  for (const auto& p : paths) list.push_back(FingerprintPath(p));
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

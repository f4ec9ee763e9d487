#include "core/train/presets.h"

#include <algorithm>
#include <cstdlib>

#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/install_paths.h"

namespace plantnerf::train {
namespace fs = std::filesystem;

namespace {

bool LooksLikePath(const std::string& s) {
  return s.find('/') != std::string::npos ||
         (s.size() > 5 && s.substr(s.size() - 5) == ".json");
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

fs::path ResolvePresetPath(const std::string& name_or_path, const fs::path& relative_to) {
  if (LooksLikePath(name_or_path)) {
    fs::path p(name_or_path);
    if (p.is_relative() && !relative_to.empty()) p = relative_to / p;
    if (!fs::is_regular_file(p)) {
      throw UserError(p.string(), "preset file not found", name_or_path, "an existing .json file");
    }
    return p;
  }
  const fs::path p = PresetDirectory() / (name_or_path + ".json");
  if (!fs::is_regular_file(p)) {
    throw UserError("--preset", "unknown preset", name_or_path,
                    "one of: " + JoinNames(AvailablePresets()) + ", or a path to a .json file");
  }
  return p;
}

Json LoadRecursive(const std::string& name_or_path, const fs::path& relative_to,
                   std::vector<std::string>* chain, std::vector<fs::path>* seen) {
  const fs::path path = ResolvePresetPath(name_or_path, relative_to);
  const fs::path canonical = fs::weakly_canonical(path);
  if (std::find(seen->begin(), seen->end(), canonical) != seen->end()) {
    throw UserError(path.string(), "preset inheritance cycle", name_or_path,
                    "a chain of \"parent\" presets without repeats");
  }
  seen->push_back(canonical);
  Json j = ReadJsonFile(path);
  if (!j.is_object()) {
    throw UserError(path.string(), "a preset must be a JSON object", DescribeJson(j), "an object");
  }
  chain->push_back(path.stem().string());
  if (!j.contains("parent")) return j;
  if (!j.at("parent").is_string()) {
    throw UserError(path.string() + ": parent", "\"parent\" must be a preset name or path",
                    DescribeJson(j.at("parent")), "a string");
  }
  const std::string parent = j.at("parent").get<std::string>();
  j.erase("parent");
  const Json base = LoadRecursive(parent, path.parent_path(), chain, seen);
  return MergeJson(base, j);
}

}  // namespace

fs::path PresetDirectory() {
  if (const char* env = std::getenv("PLANTNERF_PRESET_DIR"); env && *env) return fs::path(env);
  return ResourceDirectory(PLANTNERF_RESOURCE_DIR) / "presets";
}

std::vector<std::string> AvailablePresets() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(PresetDirectory(), ec)) {
    if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

Json MergeJson(const Json& base, const Json& overlay) {
  if (!base.is_object() || !overlay.is_object()) return overlay;
  Json out = base;
  for (auto it = overlay.begin(); it != overlay.end(); ++it) {
    if (out.contains(it.key())) {
      out[it.key()] = MergeJson(out[it.key()], it.value());
    } else {
      out[it.key()] = it.value();
    }
  }
  return out;
}

Json LoadPreset(const std::string& name_or_path) {
  std::vector<std::string> chain;
  std::vector<fs::path> seen;
  Json j = LoadRecursive(name_or_path, fs::path(), &chain, &seen);
  j.erase("parent");
  j["preset_chain"] = chain;
  if (!j.contains("name")) j["name"] = chain.front();
  if (!j.at("name").is_string()) {
    throw UserError(name_or_path + ": name", "the preset's \"name\" must be a string",
                    DescribeJson(j.at("name")), "a string");
  }
  return j;
}

}  // namespace plantnerf::train

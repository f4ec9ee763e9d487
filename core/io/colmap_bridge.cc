#include "core/io/colmap_bridge.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <system_error>

#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "core/util/logging.h"

namespace plantnerf {
namespace fs = std::filesystem;

namespace {

// The source frame index of "000012.png" (six or more digits), or -1.
int64_t SourceIndex(const std::string& name) {
  const std::string stem = fs::path(name).stem().string();
  if (stem.size() < 6 || !std::all_of(stem.begin(), stem.end(), [](unsigned char c) {
        return std::isdigit(c) != 0;
      })) {
    return -1;
  }
  return std::stoll(stem);
}

}  // namespace

std::optional<BridgeFrames> PrepareBridgeFrames(const fs::path& frames_dir,
                                                const std::vector<std::string>& selected_names,
                                                const fs::path& workspace_dir, int per_gap) {
  std::error_code ec;
  const fs::path selection_path = frames_dir / "selection.json";
  if (per_gap <= 0 || !fs::is_regular_file(selection_path, ec)) return std::nullopt;
  const Json selection = ReadJsonFile(selection_path);
  const Json summary = selection.value("summary", Json::object());
  const fs::path source = summary.value("source", std::string());
  if (source.empty() || !fs::is_regular_file(source, ec)) {
    LogInfo("pose: no bridge frames (the selection's source {} is not a video file here)",
            source.string());
    return std::nullopt;
  }
  std::map<int64_t, std::string> selected;  // source index → name
  for (const std::string& name : selected_names) {
    const int64_t index = SourceIndex(name);
    if (index < 0) {
      LogInfo("pose: no bridge frames ({} is not named by its source frame index)", name);
      return std::nullopt;
    }
    selected[index] = name;
  }
  if (selected.size() < 2) return std::nullopt;
  const std::string ext = fs::path(selected.begin()->second).extension().string();
  // Bridge indices: up to per_gap evenly spaced frames strictly inside each gap.
  std::map<int64_t, std::string> bridges;
  for (auto it = selected.begin(); std::next(it) != selected.end(); ++it) {
    const int64_t a = it->first, b = std::next(it)->first, inside = b - a - 1;
    const int64_t count = std::min<int64_t>(per_gap, inside);
    for (int64_t k = 1; k <= count; ++k) {
      const int64_t index = a + (k * (inside + 1)) / (count + 1);
      bridges[index] = fmt::format("{:06d}{}", index, ext);
    }
  }
  if (bridges.empty()) return std::nullopt;

  cv::VideoCapture capture;
  if (!capture.open(source.string(), cv::CAP_FFMPEG) || !capture.isOpened()) {
    LogInfo("pose: no bridge frames (cannot open {} as a video)", source.string());
    return std::nullopt;
  }
  const fs::path bridge_dir = workspace_dir / "bridge";
  const fs::path image_dir = workspace_dir / "images";
  fs::remove_all(bridge_dir, ec);
  fs::remove_all(image_dir, ec);
  fs::create_directories(bridge_dir);
  fs::create_directories(image_dir);
  const int64_t last = bridges.rbegin()->first;
  cv::Mat frame;
  BridgeFrames out;
  out.image_dir = image_dir;
  for (int64_t index = 0; index <= last; ++index) {
    if (!capture.read(frame) || frame.empty()) {
      LogWarning("pose: {} ended at frame {}; {} bridge frames decoded", source.string(), index,
                 out.num_bridge);
      break;
    }
    const auto it = bridges.find(index);
    if (it == bridges.end()) continue;
    AtomicFile file(bridge_dir / it->second);
    if (!cv::imwrite(file.temp_path().string(), frame)) {
      throw UserError(file.path().string(), "cannot write a bridge frame", "", "a writable folder");
    }
    file.Commit();
    ++out.num_bridge;
  }
  // Every frame COLMAP sees, in one folder, in video order.
  std::map<int64_t, fs::path> all;
  for (const auto& [index, name] : selected) all[index] = fs::absolute(frames_dir / name);
  for (const auto& [index, name] : bridges) {
    if (fs::exists(bridge_dir / name, ec)) all[index] = fs::absolute(bridge_dir / name);
  }
  for (const auto& [index, target] : all) {
    const std::string name = target.filename().string();
    fs::create_symlink(target, image_dir / name, ec);
    if (ec) throw UserError((image_dir / name).string(), "cannot link a frame", ec.message());
    out.names.push_back(name);
  }
  for (const auto& [index, name] : selected) out.selected.insert(name);
  LogInfo("pose: {} bridge frames between the {} selected ones (from {})", out.num_bridge,
          selected.size(), source.string());
  return out;
}

}  // namespace plantnerf

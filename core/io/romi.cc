#include "core/io/romi.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <set>

#include "core/io/colmap_model.h"
#include "core/io/json_values.h"
#include "core/io/romi_view.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/logging.h"

namespace plantnerf {
namespace fs = std::filesystem;

bool IsRomiScanDir(const fs::path& dir) {
  std::error_code ec;
  const fs::path meta = dir / "metadata" / "images";
  if (!fs::is_directory(meta, ec)) return false;
  for (const auto& entry : fs::directory_iterator(meta, ec)) {
    if (entry.path().extension() == ".json") return true;
  }
  return false;
}

namespace {

// Calls visit(fileset id, id, file) for every file entry of every well-formed fileset of
// files.json (none when it is missing).
void ForEachFilesetFile(const fs::path& dir,
                        const std::function<void(const std::string&, const std::string&,
                                                 const std::string&)>& visit) {
  const fs::path path = dir / "files.json";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return;
  const Json j = ReadJsonFileLenient(path);
  if (!j.is_object() || !j.contains("filesets") || !j.at("filesets").is_array()) return;
  for (const Json& fs_entry : j.at("filesets")) {
    if (!fs_entry.is_object() || !fs_entry.contains("id") || !fs_entry.at("id").is_string()) continue;
    if (!fs_entry.contains("files") || !fs_entry.at("files").is_array()) continue;
    const std::string set_id = fs_entry.at("id").get<std::string>();
    for (const Json& f : fs_entry.at("files")) {
      if (f.is_object() && f.contains("id") && f.contains("file") && f.at("id").is_string() &&
          f.at("file").is_string()) {
        visit(set_id, f.at("id").get<std::string>(), f.at("file").get<std::string>());
      }
    }
  }
}

// id → image file, from files.json (fileset "images") when present.
std::map<std::string, std::string> ImageFilesFromFilesJson(const fs::path& dir) {
  std::map<std::string, std::string> files;
  ForEachFilesetFile(dir, [&](const std::string& set_id, const std::string& id, const std::string& file) {
    if (set_id == "images") files[id] = file;
  });
  return files;
}

// id → mask file, from files.json filesets whose id names masks ("Masks_1__…", "*_mask*"): plantdb
// stores a fileset's files in the folder named after the fileset id. Case-insensitive match.
std::map<std::string, fs::path> MaskFilesFromFilesJson(const fs::path& dir) {
  std::map<std::string, fs::path> files;
  ForEachFilesetFile(dir, [&](const std::string& set_id, const std::string& id, const std::string& file) {
    std::string lower = set_id;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (lower.find("mask") == std::string::npos || set_id.find('/') != std::string::npos ||
        set_id == "." || set_id == "..") {
      return;
    }
    files[id] = dir / set_id / file;
  });
  return files;
}

// images/<id>.<ext>: the listed file, else the first file with that stem.
fs::path FindImage(const fs::path& dir, const std::string& id,
                   const std::map<std::string, std::string>& listed) {
  if (auto it = listed.find(id); it != listed.end()) return dir / "images" / it->second;
  std::error_code ec;
  for (const char* ext : {".jpg", ".png", ".jpeg", ".JPG", ".PNG", ".tif", ".tiff"}) {
    const fs::path p = dir / "images" / (id + ext);
    if (fs::exists(p, ec)) return p;
  }
  return dir / "images" / (id + ".jpg");  // missing; CheckDataset reports it
}

bool ScanUsesPhysicalScanner(const fs::path& dir) {
  std::error_code ec;
  const fs::path toml = dir / "scan.toml";
  if (!fs::is_regular_file(toml, ec)) return false;
  const std::string text = ReadFileToString(toml);
  // plantdb writes a [Scan.scanner.cnc] table; older configurations a `cnc = "…"` key.
  if (text.find("[Scan.scanner.cnc]") != std::string::npos) return true;
  size_t line = 0;
  while (line < text.size()) {
    size_t end = text.find('\n', line);
    if (end == std::string::npos) end = text.size();
    const size_t first = text.find_first_not_of(" \t", line);
    if (first < end && text.compare(first, 3, "cnc") == 0) {
      const size_t eq = text.find_first_not_of(" \t", first + 3);
      if (eq < end && text[eq] == '=') return true;
    }
    line = end + 1;
  }
  return false;
}

// "" when `toml` reads as TOML at the level this reader needs (table headers, key = value lines,
// multi-line arrays, comments); else the first line that does not, for a warning: a broken
// scan.toml hides the CNC table, and the units would silently fall back to "unknown".
std::string ScanTomlProblem(const fs::path& toml) {
  std::error_code ec;
  if (!fs::is_regular_file(toml, ec)) return "";
  const std::string text = ReadFileToString(toml);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) return "the file is empty";
  int depth = 0;  // open brackets of a multi-line array
  size_t start = 0;
  for (int number = 1; start < text.size(); ++number) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    if (line.find('\0') != std::string::npos) return fmt::format("line {} holds a NUL byte", number);
    const size_t hash = line.find('#');
    if (hash != std::string::npos && line.find('"') == std::string::npos) line.resize(hash);
    const size_t a = line.find_first_not_of(" \t\r"), b = line.find_last_not_of(" \t\r");
    if (a == std::string::npos) continue;
    line = line.substr(a, b - a + 1);
    const auto brackets = [](const std::string& t) {
      return static_cast<int>(std::count(t.begin(), t.end(), '[')) -
             static_cast<int>(std::count(t.begin(), t.end(), ']'));
    };
    if (depth > 0) {
      depth += brackets(line);
      continue;
    }
    if (line.front() == '[' && line.back() == ']') continue;  // [table] or [[array of tables]]
    const size_t eq = line.find('=');
    if (eq == std::string::npos || eq == 0) {
      return fmt::format("line {} is neither a [table] nor key = value: \"{}\"", number,
                         line.substr(0, 60));
    }
    depth = std::max(0, brackets(line.substr(eq + 1)));
  }
  if (depth > 0) return "an array is not closed at the end of the file";
  return "";
}

// ROMI's metadata/images.json gives the plant's box: "bounding_box" (virtual) or "workspace".
// `source` (if not null) receives where the box came from.
AlignedBox BoxFromImagesJson(const fs::path& dir, std::string* source) {
  const fs::path path = dir / "metadata" / "images.json";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return AlignedBox();
  const Json j = ReadJsonFileLenient(path);
  for (const char* key : {"bounding_box", "workspace"}) {
    if (!j.is_object() || !j.contains(key) || !j.at(key).is_object()) continue;
    const Json& b = j.at(key);
    AlignedBox box;
    bool ok = true;
    for (int a = 0; a < 3 && ok; ++a) {
      const char* axis = a == 0 ? "x" : a == 1 ? "y" : "z";
      const std::string ctx = fmt::format("{}: {}.{}", path.string(), key, axis);
      if (!b.contains(axis) || !b.at(axis).is_array() || b.at(axis).size() != 2) {
        ok = false;
        break;
      }
      box.min[a] = JsonFiniteNumber(b.at(axis)[0], ctx + "[0]");
      box.max[a] = JsonFiniteNumber(b.at(axis)[1], ctx + "[1]");
      if (box.min[a] > box.max[a]) {
        throw UserError(ctx, "min is larger than max",
                        fmt::format("[{}, {}]", box.min[a], box.max[a]));
      }
    }
    if (ok) {
      if (source != nullptr) {
        *source = fmt::format("the scan's {} box (metadata/images.json \"{}\")",
                              std::string(key) == "workspace" ? "workspace" : "bounding", key);
      }
      return box;
    }
  }
  return AlignedBox();
}

// A scanner pose agrees with a camera when the camera centres lie within this fraction of the
// scanner positions' spread (rms distance to their mean) of them, rms.
constexpr double kScannerAgreementFraction = 0.05;

// Sets pose_source, units and units_source: which camera blocks gave the poses, whether the
// camera centres sit at the scanner's requested positions (then the world is the CNC's
// millimetre frame), and what the scan says about its scanner.
void DescribePosesAndUnits(const fs::path& dir, RomiLayout layout,
                           const std::set<std::string>& blocks,
                           const std::vector<Eigen::Vector3d>& centres,
                           const std::vector<Eigen::Vector3d>& scanner, Dataset* dataset) {
  const bool exact = blocks.count("camera") > 0, colmap = blocks.count("colmap_camera") > 0;
  std::string how = exact && colmap ? "COLMAP (colmap_camera) for some views, exact (camera) for others"
                    : exact         ? "the virtual scanner's exact cameras (camera blocks)"
                                    : "COLMAP (colmap_camera blocks)";
  const bool cnc = ScanUsesPhysicalScanner(dir);
  const bool virtual_scan = exact && !colmap && !cnc;
  const std::string toml_problem = ScanTomlProblem(dir / "scan.toml");
  if (!toml_problem.empty()) {
    LogWarning("{}: not readable as TOML ({}); the scanner it declares is unknown, so the "
               "units may be wrong (check `plantnerf info`, or fix the file)",
               (dir / "scan.toml").string(), toml_problem);
  }
  std::optional<bool> agree;
  if (!scanner.empty() && scanner.size() == dataset->frames.size()) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : scanner) mean += p;
    mean /= static_cast<double>(scanner.size());
    double spread2 = 0, err2 = 0;
    for (size_t i = 0; i < scanner.size(); ++i) {
      spread2 += (scanner[i] - mean).squaredNorm();
      err2 += (centres[i] - scanner[i]).squaredNorm();
    }
    const double spread = std::sqrt(spread2 / scanner.size());
    const double rms = std::sqrt(err2 / scanner.size());
    agree = spread > 0 && rms <= kScannerAgreementFraction * spread;
    const std::string unit = virtual_scan ? " scene units" : " mm";
    how += fmt::format("; camera centres {:.3g}{} rms ({:.2g} % of the orbit) from the scanner's "
                       "requested positions, so the world is {}the scanner's frame",
                       rms, unit, spread > 0 ? 100.0 * rms / spread : 0.0, *agree ? "" : "NOT ");
  } else {
    how += "; no scanner positions to compare with";
  }
  dataset->pose_source = how;
  if (virtual_scan) {
    dataset->units = "unknown";
    dataset->units_source = "a virtual scan (scan.toml declares no CNC): Blender scene units";
  } else if (agree.has_value() && !*agree) {
    dataset->units = "unknown";
    dataset->units_source =
        "the camera centres are not at the scanner's millimetre positions (an unaligned COLMAP "
        "model?)";
  } else if (cnc) {
    dataset->units = "mm";
    dataset->units_source = "scan.toml declares the plant imager's CNC, whose frame is in mm";
  } else if (layout == RomiLayout::kImager2019 && agree.value_or(false)) {
    dataset->units = "mm";
    dataset->units_source = "the camera centres sit at the plant imager's CNC positions (mm)";
  } else {
    dataset->units = "unknown";
    dataset->units_source = "neither a CNC in scan.toml nor scanner positions that match the cameras";
  }
  if (!toml_problem.empty()) dataset->units_source += " (scan.toml is broken: " + toml_problem + ")";
}

}  // namespace

Dataset ReadRomiScan(const fs::path& dir, const std::string& channel) {
  RequireDirectory(dir, "ROMI scan folder");
  const fs::path meta = dir / "metadata" / "images";
  RequireDirectory(meta, "ROMI metadata/images folder");
  std::vector<fs::path> jsons;
  for (const auto& entry : fs::directory_iterator(meta)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json") jsons.push_back(entry.path());
  }
  std::sort(jsons.begin(), jsons.end());
  if (jsons.empty()) throw UserError(meta.string(), "no .json files", "", "one per image");

  // Every file's layout first: a scan is in one layout.
  struct View {
    fs::path path;
    Json json;
    RomiViewHeader header;
  };
  std::vector<View> views;
  const View* first_of[2] = {nullptr, nullptr};
  for (const fs::path& path : jsons) {
    Json j = ReadJsonFileLenient(path);
    RomiViewHeader header = ReadRomiViewHeader(j, path);
    views.push_back({path, std::move(j), std::move(header)});
  }
  for (const View& v : views) {
    const int k = static_cast<int>(v.header.layout);
    if (first_of[k] == nullptr) first_of[k] = &v;
  }
  if (first_of[0] != nullptr && first_of[1] != nullptr) {
    const View& a = *first_of[static_cast<int>(RomiLayout::kPlantDb)];
    const View& b = *first_of[static_cast<int>(RomiLayout::kImager2019)];
    throw UserError(meta.string(), "mixes the two ROMI metadata layouts",
                    fmt::format("{} is plantdb (channel \"{}\"), {} is plant-imager 2019-2020 "
                                "(no channel, pose in radians)",
                                a.path.filename().string(), a.header.channel,
                                b.path.filename().string()),
                    "every metadata/images/*.json in one layout");
  }
  const RomiLayout layout = views.front().header.layout;
  if (layout == RomiLayout::kImager2019 && channel != "rgb") {
    throw UserError(meta.string(), "the plant-imager 2019-2020 layout has rgb views only",
                    fmt::format("channel \"{}\"", channel), "channel \"rgb\"");
  }

  const auto listed = ImageFilesFromFilesJson(dir);
  const auto listed_masks = MaskFilesFromFilesJson(dir);
  std::set<std::string> ids;  // every view id, to find a view's `background` channel
  for (const View& v : views) ids.insert(v.header.id);
  Dataset dataset;
  dataset.source_format = "romi";
  dataset.layout = RomiLayoutName(layout);
  dataset.layout_note = RomiLayoutDescription(layout);
  dataset.convention = "cam_from_world, OpenCV camera axes (rotmat/tvec, COLMAP style)";
  dataset.root = dir;
  std::set<std::string> blocks;
  // Camera centres beside the scanner's requested positions, for the frames that have both.
  std::vector<Eigen::Vector3d> centres, scanner;
  for (const View& v : views) {
    if (v.header.channel != channel) continue;
    const RomiViewCamera cam = ReadRomiViewCamera(v.json, v.path, v.header);
    blocks.insert(cam.block);
    DatasetFrame frame;
    frame.name = v.header.id;
    frame.image_path = FindImage(dir, v.header.id, listed);
    frame.cam_from_world = cam.cam_from_world;
    // The plant mask: a mask fileset's file for this view, else the virtual scanner's exact
    // `background` channel of the same shot (non-zero = background).
    if (auto it = listed_masks.find(v.header.id); it != listed_masks.end()) {
      frame.mask_path = it->second;
    } else if (const std::string suffix = "_" + v.header.channel;
               v.header.id.size() > suffix.size() &&
               v.header.id.compare(v.header.id.size() - suffix.size(), suffix.size(), suffix) == 0) {
      const std::string background =
          v.header.id.substr(0, v.header.id.size() - suffix.size()) + "_background";
      std::error_code ec;
      if (const fs::path p = FindImage(dir, background, listed);
          ids.count(background) > 0 && fs::is_regular_file(p, ec)) {
        frame.mask_path = p;
        frame.mask_marks_background = true;
      }
    }
    int index = -1;
    for (size_t c = 0; c < dataset.cameras.size(); ++c) {
      if (dataset.cameras[c] == cam.camera) index = static_cast<int>(c);
    }
    if (index < 0) {
      index = static_cast<int>(dataset.cameras.size());
      dataset.cameras.push_back(cam.camera);
    }
    frame.camera_index = index;
    if (v.header.scanner_position_mm) {
      centres.push_back(CameraCenterInWorld(frame.cam_from_world));
      scanner.push_back(*v.header.scanner_position_mm);
    }
    dataset.frames.push_back(std::move(frame));
  }
  if (dataset.frames.empty()) {
    throw UserError(meta.string(), fmt::format("no frames of channel \"{}\"", channel), "",
                    "metadata/images/<id>_" + channel + ".json files");
  }
  DescribePosesAndUnits(dir, layout, blocks, centres, scanner, &dataset);
  dataset.bounds = BoxFromImagesJson(dir, &dataset.bounds_source);
  return dataset;
}

}  // namespace plantnerf

#include "core/io/romi.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "core/io/colmap_model.h"
#include "core/io/json_values.h"
#include "core/util/check.h"
#include "core/util/file.h"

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

// id → image file, from files.json (fileset "images") when present.
std::map<std::string, std::string> ImageFilesFromFilesJson(const fs::path& dir) {
  std::map<std::string, std::string> files;
  const fs::path path = dir / "files.json";
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return files;
  const Json j = ReadJsonFileLenient(path);
  if (!j.is_object() || !j.contains("filesets") || !j.at("filesets").is_array()) return files;
  for (const Json& fs_entry : j.at("filesets")) {
    if (!fs_entry.is_object() || fs_entry.value("id", "") != "images") continue;
    if (!fs_entry.contains("files") || !fs_entry.at("files").is_array()) continue;
    for (const Json& f : fs_entry.at("files")) {
      if (f.is_object() && f.contains("id") && f.contains("file") && f.at("id").is_string() &&
          f.at("file").is_string()) {
        files[f.at("id").get<std::string>()] = f.at("file").get<std::string>();
      }
    }
  }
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
  return text.find("[Scan.scanner.cnc]") != std::string::npos;
}

// ROMI's metadata/images.json gives the plant's box: "bounding_box" (virtual) or "workspace".
AlignedBox BoxFromImagesJson(const fs::path& dir) {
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
    if (ok) return box;
  }
  return AlignedBox();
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

  const auto listed = ImageFilesFromFilesJson(dir);
  Dataset dataset;
  dataset.source_format = "romi";
  dataset.convention = "cam_from_world, OpenCV camera axes (ROMI rotmat/tvec, COLMAP style)";
  dataset.units = ScanUsesPhysicalScanner(dir) ? "mm" : "unknown";
  dataset.root = dir;
  bool any_colmap_block = false;
  for (const fs::path& path : jsons) {
    const std::string where = path.string();
    const std::string id = path.stem().string();
    const Json j = ReadJsonFileLenient(path);
    if (!j.is_object()) throw UserError(where, "top level is not a JSON object", DescribeJson(j));
    // Which channel: the "channel" key, else the id suffix "_<channel>".
    std::string this_channel;
    if (j.contains("channel") && j.at("channel").is_string()) {
      this_channel = j.at("channel").get<std::string>();
    } else if (const auto us = id.rfind('_'); us != std::string::npos) {
      this_channel = id.substr(us + 1);
    }
    if (this_channel != channel) continue;

    const char* block_key = j.contains("colmap_camera") ? "colmap_camera" : "camera";
    if (!j.contains(block_key)) {
      throw UserError(where, "missing key \"camera\" (or \"colmap_camera\")", "",
                      "a camera block with camera_model, rotmat and tvec");
    }
    any_colmap_block = any_colmap_block || std::string(block_key) == "colmap_camera";
    const Json& block = j.at(block_key);
    const std::string bctx = where + ": " + block_key;
    if (!block.is_object()) throw UserError(bctx, "is not a JSON object", DescribeJson(block));
    const Json& model = [&]() -> const Json& {
      if (!block.contains("camera_model")) {
        throw UserError(bctx, "missing key \"camera_model\"", "", "{model, width, height, params}");
      }
      return block.at("camera_model");
    }();
    const std::string mctx = bctx + ".camera_model";
    ColmapCamera cc;
    cc.model = JsonGet<std::string>(model, "model", mctx, "a COLMAP model name such as \"OPENCV\"");
    if (!model.contains("width")) throw UserError(mctx, "missing key \"width\"", "", "a positive integer");
    if (!model.contains("height")) throw UserError(mctx, "missing key \"height\"", "", "a positive integer");
    cc.width = static_cast<uint64_t>(JsonPositiveInt(model.at("width"), mctx + ".width"));
    cc.height = static_cast<uint64_t>(JsonPositiveInt(model.at("height"), mctx + ".height"));
    if (!model.contains("params") || !model.at("params").is_array()) {
      throw UserError(mctx, "missing key \"params\"", "", "an array of camera parameters");
    }
    for (size_t k = 0; k < model.at("params").size(); ++k) {
      cc.params.push_back(JsonFiniteNumber(model.at("params")[k], fmt::format("{}.params[{}]", mctx, k)));
    }
    const Camera camera = CameraFromColmap(cc, mctx);
    if (!block.contains("rotmat")) throw UserError(bctx, "missing key \"rotmat\"", "", "a 3x3 rotation");
    if (!block.contains("tvec")) throw UserError(bctx, "missing key \"tvec\"", "", "3 numbers");
    const Eigen::Matrix3d r = JsonMatrix(block.at("rotmat"), 3, 3, bctx + ".rotmat");
    std::string why;
    if (!IsRotationMatrix(r, 1e-3, &why)) throw UserError(bctx + ".rotmat", why);
    const Json& tv = block.at("tvec");
    if (!tv.is_array() || tv.size() != 3) {
      throw UserError(bctx + ".tvec", "is not 3 numbers", DescribeJson(tv), "an array of 3 numbers");
    }
    Eigen::Vector3d t;
    for (int k = 0; k < 3; ++k) t[k] = JsonFiniteNumber(tv[k], fmt::format("{}.tvec[{}]", bctx, k));

    DatasetFrame frame;
    frame.name = id;
    frame.image_path = FindImage(dir, id, listed);
    Matrix3x4d m;
    m << r, t;
    frame.cam_from_world = Rigid3::FromMatrix(m);
    int index = -1;
    for (size_t c = 0; c < dataset.cameras.size(); ++c) {
      if (dataset.cameras[c] == camera) index = static_cast<int>(c);
    }
    if (index < 0) {
      index = static_cast<int>(dataset.cameras.size());
      dataset.cameras.push_back(camera);
    }
    frame.camera_index = index;
    dataset.frames.push_back(std::move(frame));
  }
  if (dataset.frames.empty()) {
    throw UserError(meta.string(), fmt::format("no frames of channel \"{}\"", channel), "",
                    "metadata/images/<id>_" + channel + ".json files");
  }
  if (any_colmap_block) dataset.convention += "; poses from COLMAP (colmap_camera)";
  dataset.bounds = BoxFromImagesJson(dir);
  return dataset;
}

}  // namespace plantnerf

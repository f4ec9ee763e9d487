#include "core/io/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/io/colmap_model.h"
#include "core/io/image.h"
#include "core/io/mask_io.h"
#include "core/io/romi.h"
#include "core/io/transforms_json.h"
#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf {
namespace fs = std::filesystem;

std::vector<Eigen::Vector3d> Dataset::CameraCentersInWorld() const {
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(frames.size());
  for (const auto& f : frames) centres.push_back(CameraCenterInWorld(f.cam_from_world));
  return centres;
}

bool LoadDatasetOptions::IsValid(std::string* error) const {
  auto fail = [&](std::string msg) {
    if (error) *error = std::move(msg);
    return false;
  };
  if (!(bounds_trim_fraction >= 0 && bounds_trim_fraction < 0.5)) {
    return fail(fmt::format("bounds_trim_fraction must be in [0, 0.5) (got {})", bounds_trim_fraction));
  }
  if (!(bounds_margin >= 0 && std::isfinite(bounds_margin))) {
    return fail(fmt::format("bounds_margin must be ≥ 0 (got {})", bounds_margin));
  }
  if (romi_channel.empty()) return fail("romi_channel must not be empty");
  return true;
}

namespace {

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// The folder COLMAP image names are relative to.
fs::path ColmapImageDir(const fs::path& model_dir, const ColmapModel& model,
                        const LoadDatasetOptions& options) {
  if (!options.image_dir.empty()) return options.image_dir;
  const fs::path m = fs::absolute(model_dir).lexically_normal();
  fs::path root = m.parent_path();
  const std::string name = m.filename().string();
  const bool numbered = !name.empty() && std::all_of(name.begin(), name.end(), ::isdigit);
  if (numbered && m.parent_path().filename() == "sparse") root = m.parent_path().parent_path();
  if (name == "sparse") root = m.parent_path();
  std::vector<fs::path> candidates = {root / "images", m.parent_path() / "images", m / "images",
                                      root, m};
  const std::string first = model.images.empty() ? "" : model.images.begin()->second.name;
  for (const auto& c : candidates) {
    if (!first.empty() && IsFile(c / first)) return c;
  }
  for (const auto& c : candidates) {
    if (IsDir(c) && c.filename() == "images") return c;
  }
  return root / "images";
}

std::string DescribeFolder(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_empty(dir, ec)) return "an empty folder";
  return "a folder";
}

}  // namespace

std::string DetectDatasetFormat(const fs::path& path, fs::path* resolved) {
  auto set = [&](const fs::path& p, const char* format) {
    if (resolved) *resolved = p;
    return std::string(format);
  };
  if (IsFile(path)) {
    if (path.extension() == ".json") return set(path, "transforms.json");
    return "";
  }
  if (!IsDir(path)) return "";
  if (IsFile(path / "transforms.json")) return set(path / "transforms.json", "transforms.json");
  if (IsColmapModelDir(path)) return set(path, "colmap");
  if (IsColmapModelDir(path / "sparse" / "0")) return set(path / "sparse" / "0", "colmap");
  if (IsColmapModelDir(path / "sparse")) return set(path / "sparse", "colmap");
  if (IsColmapModelDir(path / "poses")) return set(path / "poses", "colmap");
  if (IsFile(path / "poses" / "transforms.json")) {
    return set(path / "poses" / "transforms.json", "transforms.json");
  }
  if (IsRomiScanDir(path)) return set(path, "romi");
  return "";
}

Dataset LoadDataset(const fs::path& path, const LoadDatasetOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("LoadDatasetOptions", error);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw UserError(path.string(), "dataset not found (no such file or folder)");
  fs::path resolved;
  const std::string format = DetectDatasetFormat(path, &resolved);
  Dataset dataset;
  std::string where;
  if (format == "transforms.json") {
    where = resolved.string();
    dataset = ReadTransformsJson(resolved);
    dataset.root = resolved.parent_path();
  } else if (format == "colmap") {
    where = resolved.string();
    const ColmapModel model = ReadColmapModel(resolved);
    dataset = DatasetFromColmap(model, ColmapImageDir(resolved, model, options), where);
    dataset.root = resolved;
    if (dataset.frames.empty()) throw UserError(where, "the COLMAP model has no registered images");
  } else if (format == "romi") {
    where = (resolved / "metadata" / "images").string();
    dataset = ReadRomiScan(resolved, options.romi_channel);
  } else {
    throw UserError(path.string(),
                    IsDir(path) ? "not a recognised dataset (" + DescribeFolder(path) + ")"
                                : "not a recognised dataset file",
                    "",
                    "a transforms.json file or a folder with one, a COLMAP sparse model "
                    "(cameras/images/points3D .bin or .txt, or sparse/0/ below), or a ROMI scan "
                    "(metadata/images/*.json)");
  }
  CheckDataset(dataset, options, where);
  AttachDefaultMaskFolders(&dataset);  // masks/ beside the images, where the reader named none
  if (dataset.bounds.IsEmpty()) {
    dataset.bounds = ComputeSceneBounds(dataset, options);
    dataset.bounds_source = dataset.points_in_world.size() >= 8
                                ? "computed from the SfM points (trimmed, with a margin)"
                                : "computed from the cameras (what they see around their look-at point)";
  }
  return dataset;
}

void CheckDataset(const Dataset& dataset, const LoadDatasetOptions& options, const std::string& where_in) {
  const std::string where = where_in.empty() ? "dataset" : where_in;
  if (dataset.frames.empty()) throw UserError(where, "the dataset has no frames");
  if (dataset.cameras.empty()) throw UserError(where, "the dataset has no cameras");
  for (size_t i = 0; i < dataset.cameras.size(); ++i) {
    std::string error;
    if (!dataset.cameras[i].IsValid(&error)) {
      throw UserError(where, fmt::format("camera {} is invalid: {}", i, error));
    }
  }
  std::set<std::string> names;
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    const DatasetFrame& f = dataset.frames[i];
    const std::string fctx = fmt::format("{}: frame {} (\"{}\")", where, i, f.name);
    if (f.camera_index < 0 || f.camera_index >= static_cast<int>(dataset.cameras.size())) {
      throw UserError(fctx, "camera index out of range", std::to_string(f.camera_index),
                      fmt::format("0..{}", dataset.cameras.size() - 1));
    }
    const Eigen::Quaterniond& q = f.cam_from_world.rotation;
    if (!q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-6) {
      throw UserError(fctx, "rotation is not a finite unit quaternion",
                      fmt::format("|q| = {}", q.norm()));
    }
    if (!f.cam_from_world.translation.allFinite()) throw UserError(fctx, "translation is not finite");
    if (!names.insert(f.name).second) throw UserError(fctx, "duplicate frame name");
  }
  if (options.check_images_exist || options.check_image_size || options.check_all_image_sizes) {
    for (size_t i = 0; i < dataset.frames.size(); ++i) {
      const DatasetFrame& f = dataset.frames[i];
      if (!IsFile(f.image_path)) {
        std::error_code ec;
        throw UserError(f.image_path.string(),
                        fs::exists(f.image_path, ec) ? "image path is not a file" : "image file not found",
                        "", fmt::format("the image of frame \"{}\" listed in {}", f.name, where));
      }
      const bool check_size = options.check_all_image_sizes || (options.check_image_size && i == 0);
      if (check_size) {
        const ImageSize size = ReadImageSize(f.image_path);
        const Camera& cam = dataset.cameras[f.camera_index];
        if (size.width != cam.width || size.height != cam.height) {
          throw UserError(f.image_path.string(), "image size does not match its camera",
                          fmt::format("{}x{}", size.width, size.height),
                          fmt::format("{}x{} from {}", cam.width, cam.height, where));
        }
      }
      if (!options.check_images_exist && !options.check_all_image_sizes) break;  // first only
    }
  }
}

LookAtSummary ComputeLookAt(const Dataset& dataset) {
  LookAtSummary s;
  if (dataset.frames.size() < 2) return s;
  std::vector<Eigen::Vector3d> origins, dirs;
  for (const auto& f : dataset.frames) {
    origins.push_back(CameraCenterInWorld(f.cam_from_world));
    dirs.push_back(ViewingDirectionInWorld(f.cam_from_world));
  }
  const auto fit = ClosestPointToLines(origins, dirs);
  if (!fit) return s;
  int in_front = 0;
  double sum = 0;
  for (size_t i = 0; i < origins.size(); ++i) {
    if ((fit->point - origins[i]).dot(dirs[i]) > 0) ++in_front;
    sum += (fit->point - origins[i]).norm();
  }
  if (2 * in_front < static_cast<int>(origins.size())) return s;
  s.ok = true;
  s.point = fit->point;
  s.mean_distance = sum / origins.size();
  s.rms_axis_distance = fit->rms_distance;
  s.max_axis_distance = fit->max_distance;
  return s;
}

AlignedBox ComputeSceneBounds(const Dataset& dataset, const LoadDatasetOptions& options) {
  const auto& pts = dataset.points_in_world;
  if (pts.size() >= 8) {
    AlignedBox box;
    const size_t n = pts.size();
    const size_t lo = static_cast<size_t>(std::floor(options.bounds_trim_fraction * n));
    const size_t hi = std::max(lo, n - 1 - lo);
    std::vector<double> v(n);
    for (int a = 0; a < 3; ++a) {
      for (size_t i = 0; i < n; ++i) v[i] = pts[i][a];
      std::nth_element(v.begin(), v.begin() + lo, v.end());
      box.min[a] = v[lo];
      std::nth_element(v.begin(), v.begin() + hi, v.end());
      box.max[a] = v[hi];
    }
    const Eigen::Vector3d size = box.Size();
    box.min -= options.bounds_margin * size;
    box.max += options.bounds_margin * size;
    return box;
  }
  const LookAtSummary look = ComputeLookAt(dataset);
  if (look.ok && look.mean_distance > 0) {
    double tan_half = 0;
    for (const Camera& c : dataset.cameras) {
      tan_half = std::max({tan_half, 0.5 * c.width / c.fx, 0.5 * c.height / c.fy});
    }
    const double half = std::min(look.mean_distance * tan_half, look.mean_distance);
    return AlignedBox(look.point.array() - half, look.point.array() + half);
  }
  // Forward-facing or a single camera: the camera centres pushed forward by their spread.
  AlignedBox centres;
  Eigen::Vector3d mean_centre = Eigen::Vector3d::Zero(), mean_dir = Eigen::Vector3d::Zero();
  for (const auto& f : dataset.frames) {
    const Eigen::Vector3d c = CameraCenterInWorld(f.cam_from_world);
    centres.Extend(c);
    mean_centre += c;
    mean_dir += ViewingDirectionInWorld(f.cam_from_world);
  }
  mean_centre /= static_cast<double>(dataset.frames.size());
  if (mean_dir.norm() > 0) mean_dir.normalize();
  double spread = centres.IsEmpty() ? 0.0 : centres.Size().norm();
  if (!(spread > 0)) spread = 1.0;
  const Eigen::Vector3d centre = mean_centre + spread * mean_dir;
  return AlignedBox(centre.array() - spread, centre.array() + spread);
}

}  // namespace plantnerf

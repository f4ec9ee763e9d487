// ComputeHeldoutImageMetrics (protocol.h): SSIM / PSNR of a plant's held-out maps.
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "core/eval/image_metrics.h"
#include "core/eval/protocol.h"
#include "core/io/dataset.h"
#include "core/io/image.h"
#include "core/util/file.h"
#include "core/util/json.h"

namespace plantnerf::eval {
namespace fs = std::filesystem;
namespace {

// Frame name → image path of the dataset the model was trained on (model/config.json
// data.dataset), for projects whose images live outside the project (a dataset trained in place with
// `plantnerf train DATASET -o P`). Empty when there is no such dataset or it does not load.
std::map<std::string, fs::path> DatasetImages(const fs::path& plant_dir) {
  std::map<std::string, fs::path> images;
  try {
    const Json config = ReadJsonFile(plant_dir / "model" / "config.json");
    const Json data = config.value("data", Json::object());  // core/train/project.cc DataSectionJson
    if (!data.contains("dataset") || !data["dataset"].is_string()) return images;
    const Dataset dataset = LoadDataset(data["dataset"].get<std::string>());
    for (const DatasetFrame& f : dataset.frames) images[f.name] = f.image_path;
  } catch (const std::exception&) {
    images.clear();  // no dataset images: the project's own folders are all there is
  }
  return images;
}

// The ground-truth image of a view named `name` (as in transforms.json, relative to poses/;
// else the trained dataset's image of that frame, loaded once into `dataset`).
std::optional<fs::path> FindGroundTruth(const fs::path& plant_dir, const std::string& name,
                                        std::optional<std::map<std::string, fs::path>>* dataset) {
  std::error_code ec;
  const fs::path n(name);
  for (const fs::path& candidate :
       {plant_dir / "poses" / n, plant_dir / n, plant_dir / "frames" / n.filename(),
        plant_dir / "images" / n.filename()}) {
    if (fs::is_regular_file(candidate, ec)) return candidate.lexically_normal();
  }
  if (!dataset->has_value()) *dataset = DatasetImages(plant_dir);
  const auto it = (*dataset)->find(name);
  if (it != (*dataset)->end() && fs::is_regular_file(it->second, ec)) return it->second;
  return std::nullopt;
}

// RGB copy of an image (grey replicated, alpha composited over black, the training default).
Image ToRgb(const Image& in) {
  if (in.channels == 3) return in;
  Image out(in.width, in.height, 3);
  for (int y = 0; y < in.height; ++y) {
    for (int x = 0; x < in.width; ++x) {
      const float a = in.channels == 4 ? in.at(x, y, 3) : 1.0f;
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = in.rgb(x, y)[c] * a;
    }
  }
  return out;
}

}  // namespace

HeldoutImageMetrics ComputeHeldoutImageMetrics(const fs::path& plant_dir) {
  HeldoutImageMetrics m;
  m.ssim = m.psnr = std::numeric_limits<double>::quiet_NaN();
  const fs::path json_path = plant_dir / "maps" / "uncertainty.json";
  std::error_code ec;
  if (!fs::is_regular_file(json_path, ec)) {
    m.note = "no maps/uncertainty.json (SSIM not computed)";
    return m;
  }
  double ssim_sum = 0.0, psnr_sum = 0.0;
  std::optional<std::map<std::string, fs::path>> dataset;  // loaded when first needed
  std::vector<std::string> problems;
  try {
    const Json j = ReadJsonFile(json_path);
    if (!j.contains("views") || !j["views"].is_array()) {
      m.note = json_path.string() + ": no \"views\" array (SSIM not computed)";
      return m;
    }
    for (const Json& v : j["views"]) {
      if (!v.value("heldout", false)) continue;
      const std::string stem = v.value("stem", "");
      const std::string name = v.value("name", "");
      const fs::path rendered = plant_dir / "maps" / (stem + "_rgb.tiff");
      const auto truth = FindGroundTruth(plant_dir, name, &dataset);
      if (stem.empty() || !fs::is_regular_file(rendered, ec) || !truth) {
        problems.push_back(fmt::format("view {}: {} or its image missing", stem, rendered.filename().string()));
        continue;
      }
      try {
        const Image pred = ToRgb(LoadImage(rendered));
        Image gt = ToRgb(LoadImage(*truth));
        if (gt.width != pred.width && pred.width > 0 && gt.width % pred.width == 0 &&
            gt.width / pred.width == gt.height / std::max(1, pred.height)) {
          gt = DownscaleImage(gt, gt.width / pred.width);
        }
        if (gt.width != pred.width || gt.height != pred.height) {
          problems.push_back(fmt::format("view {}: render {}x{} vs image {}x{}", stem, pred.width,
                                         pred.height, gt.width, gt.height));
          continue;
        }
        const ImageView a{pred.pixels, pred.width, pred.height, 3};
        const ImageView b{gt.pixels, gt.width, gt.height, 3};
        ssim_sum += Ssim(a, b);
        psnr_sum += Psnr(a, b);
        ++m.views;
      } catch (const std::exception& e) {
        problems.push_back(fmt::format("view {}: {}", stem, e.what()));
      }
    }
  } catch (const std::exception& e) {
    m.note = e.what();
    return m;
  }
  if (m.views > 0) {
    m.ssim = ssim_sum / m.views;
    m.psnr = psnr_sum / m.views;
  }
  if (!problems.empty()) {
    m.note = fmt::format("{} held-out view(s) skipped for SSIM ({})", problems.size(), problems.front());
  } else if (m.views == 0) {
    m.note = "no held-out views in maps/uncertainty.json";
  }
  return m;
}

}  // namespace plantnerf::eval

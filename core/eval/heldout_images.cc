// ComputeHeldoutImageMetrics (protocol.h): SSIM / PSNR of a plant's held-out maps.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "core/eval/image_metrics.h"
#include "core/eval/protocol.h"
#include "core/project/project_files.h"
#include "core/io/image.h"
#include "core/util/file.h"
#include "core/util/json.h"

namespace plantnerf::eval {
namespace fs = std::filesystem;
namespace {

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
  const project::ProjectLayout layout(plant_dir);
  const fs::path json_path = layout.MapsIndexFile();
  std::error_code ec;
  if (!fs::is_regular_file(json_path, ec)) {
    m.note = fmt::format("no {} (SSIM not computed)", json_path.string());
    return m;
  }
  double ssim_sum = 0.0, psnr_sum = 0.0;
  project::GroundTruthFinder ground_truth(layout);
  std::vector<std::string> problems;
  try {
    project::MapsIndex index;
    try {
      index = project::ReadMapsIndex(layout);
    } catch (const UserError& e) {
      m.note = std::string(e.what()) + " (SSIM not computed)";
      return m;
    }
    for (const project::MapsIndexView& v : index.HeldoutViews()) {
      const std::string& stem = v.stem;
      const fs::path rendered = layout.MapsDir() / (stem + "_rgb.tiff");
      const auto truth = ground_truth.Find(v.name);
      if (stem.empty() || !fs::is_regular_file(rendered, ec) || !truth) {
        problems.push_back(fmt::format("view {}: {} or its image missing", stem, rendered.filename().string()));
        continue;
      }
      try {
        const Image pred = ToRgb(LoadImage(rendered));
        Image gt = ToRgb(LoadImage(truth->path));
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
    m.note = "no held-out views in " + json_path.string();
  }
  return m;
}

}  // namespace plantnerf::eval

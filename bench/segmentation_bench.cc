// Automatic segmentation against known masks: segments every frame of a dataset with
// core/masks (ignoring the given masks) and compares each with the frame's given mask (synth
// plants: masks/ beside the images; ROMI virtual: the inverted `background` channel, or with
// --romi-organs the organ channels leaf, stem, flower, fruit, pedicel: any non-zero; with
// --coverage a synth plant's coverage/ files, the exact masks of its motion-blurred frames).
//
//   bench_segmentation DATASET [--method best|exg|exg_exr|border] [--every N] [--romi-organs|--coverage [--coverage-threshold T]]
//                      [--set '{"morph_radius_px": 0}'] (any MaskOptions keys)
//
// Prints one line per frame (IoU, plant fractions, method) and the mean and minimum IoU; docs/results.md
// ("Segmentation") has the figures.
#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>

#include "core/io/dataset.h"
#include "core/io/mask_io.h"
#include "core/masks/segmentation.h"
#include "core/util/check.h"
#include "core/util/json.h"

namespace fs = std::filesystem;
using namespace plantnerf;

namespace {

// The ROMI organ channels of the view whose rgb image is `rgb` ("00012_rgb.png") are soft
// coverages; the plant is where any of leaf, stem, flower, fruit, pedicel is non-zero.
Mask RomiOrganUnion(const fs::path& rgb) {
  const std::string stem = rgb.stem().string();
  const std::string shot = stem.substr(0, stem.rfind('_'));
  cv::Mat sum;
  for (const char* organ : {"leaf", "stem", "flower", "fruit", "pedicel"}) {
    const fs::path p = rgb.parent_path() / (shot + "_" + organ + rgb.extension().string());
    cv::Mat m = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    if (m.empty()) continue;
    m.convertTo(m, CV_32F);
    sum = sum.empty() ? m : sum + m;
  }
  if (sum.empty()) throw UserError(rgb.string(), "no organ masks beside the image");
  Mask out(sum.cols, sum.rows);
  for (int y = 0; y < sum.rows; ++y) {
    for (int x = 0; x < sum.cols; ++x) {
      out.pixels[static_cast<size_t>(y) * sum.cols + x] = sum.at<float>(y, x) > 0.0f ? 255 : 0;
    }
  }
  return out;
}

// A synth coverage file (plantnerf synth --coverage): plant where the coverage is above
// `threshold` (127: more than half the shutter's sub-frames see it; 0: any of them).
Mask CoverageMask(const fs::path& path, int threshold) {
  const cv::Mat m = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw UserError(path.string(), "coverage file not found or unreadable");
  Mask out(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) out.pixels[static_cast<size_t>(y) * m.cols + x] = m.at<uint8_t>(y, x) > threshold ? 255 : 0;
  }
  return out;
}

int Main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: bench_segmentation DATASET [--method M] [--every N] [--romi-organs]\n";
    return 2;
  }
  masks::MaskOptions options;
  int every = 1;
  bool organs = false;
  bool coverage = false;  // truth from <root>/coverage/<stem>.png (synth --coverage)
  int coverage_threshold = 127;  // plant where the coverage is above this (0: any sub-frame)
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--method" && i + 1 < argc) {
      options.method = argv[++i];
    } else if (a == "--every" && i + 1 < argc) {
      every = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--set" && i + 1 < argc) {
      options.UpdateFromJson(Json::parse(argv[++i]), "--set");
    } else if (a == "--coverage") {
      coverage = true;
    } else if (a == "--coverage-threshold" && i + 1 < argc) {
      coverage = true;
      coverage_threshold = std::atoi(argv[++i]);
    } else if (a == "--romi-organs") {
      organs = true;
    } else {
      throw UserError(a, "unknown argument", "", "--method, --every, --set JSON, --romi-organs, --coverage");
    }
  }
  std::string error;
  if (!options.IsValid(&error)) throw UserError("--method", error);
  const Dataset dataset = LoadDataset(argv[1]);
  double sum = 0, worst = 1, seconds = 0;
  int n = 0;
  for (size_t i = 0; i < dataset.frames.size(); i += every) {
    const DatasetFrame& f = dataset.frames[i];
    // No given mask (a real capture): the automatic mask is described, IoU is not computed.
    const bool has_truth = organs || coverage || !f.mask_path.empty();
    const Mask truth = organs     ? RomiOrganUnion(f.image_path)
                       : coverage ? CoverageMask(dataset.root / "coverage" /
                                                 (f.image_path.stem().string() + ".png"), coverage_threshold)
                       : has_truth ? LoadMaskFile(f.mask_path, f.mask_marks_background)
                                   : Mask();
    const cv::Mat bgr = cv::imread(f.image_path.string(), cv::IMREAD_COLOR);
    const auto t0 = std::chrono::steady_clock::now();
    const masks::SegmentationResult r = masks::SegmentImage(bgr, options);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!has_truth) {
      fmt::print("{:<28} plant {:.4f}  {}  {}\n", f.name, r.plant_fraction, r.method, r.note);
      continue;
    }
    const double iou = MaskIoU(r.mask, truth);
    fmt::print("{:<28} IoU {:.4f}  plant {:.4f} (truth {:.4f})  {}  {}\n", f.name, iou,
               r.plant_fraction, PlantFraction(truth), r.method, r.note);
    sum += iou;
    worst = std::min(worst, iou);
    ++n;
  }
  if (n == 0) return 0;
  fmt::print("frames {}  mean IoU {:.4f}  min IoU {:.4f}  ({:.1f} ms per frame, method {})\n", n,
             sum / n, worst, 1e3 * seconds / n, options.method);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}

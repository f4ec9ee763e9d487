// A synthetic plant photograph with its exact mask, for the segmentation tests: leaves (filled
// ellipses in several shades of `leaf_bgr`) and a thin stem on a textured, noisy background.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "core/io/mask_io.h"
#include "core/util/rng.h"

namespace plantnerf::testing {

struct SyntheticPlant {
  cv::Mat bgr;  // 8-bit BGR
  Mask truth;   // 255 = plant
};

// `background_bgr` is the mean background colour; a gradient and pixel noise of ±`noise` are added.
inline SyntheticPlant MakeSyntheticPlant(int width, int height, cv::Scalar leaf_bgr,
                                         cv::Scalar background_bgr, uint64_t seed,
                                         double noise = 12.0, int leaves = 7) {
  Rng rng(seed);
  SyntheticPlant out;
  out.bgr = cv::Mat(height, width, CV_8UC3);
  cv::Mat truth = cv::Mat::zeros(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double ramp = 20.0 * (static_cast<double>(x) / width - 0.5);
      cv::Vec3b& p = out.bgr.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        p[c] = cv::saturate_cast<uint8_t>(background_bgr[c] + ramp + noise * (2 * rng.Uniform() - 1));
      }
    }
  }
  const cv::Point centre(width / 2, height / 2);
  cv::Mat plant = out.bgr.clone();
  cv::line(plant, cv::Point(width / 2, height - 1), centre, leaf_bgr * 0.8, 2);
  cv::line(truth, cv::Point(width / 2, height - 1), centre, 255, 2);
  for (int i = 0; i < leaves; ++i) {
    const double angle = 2 * M_PI * i / leaves + 0.3 * rng.Uniform();
    const double length = 0.18 * std::min(width, height) * (0.7 + 0.6 * rng.Uniform());
    const cv::Point tip(centre.x + static_cast<int>(length * std::cos(angle)),
                        centre.y + static_cast<int>(length * std::sin(angle)));
    const cv::Point mid((centre.x + tip.x) / 2, (centre.y + tip.y) / 2);
    const cv::Size axes(static_cast<int>(length / 2), static_cast<int>(length / 5));
    const double shade = 0.75 + 0.35 * rng.Uniform();
    cv::ellipse(plant, mid, axes, angle * 180 / M_PI, 0, 360, leaf_bgr * shade, cv::FILLED);
    cv::ellipse(truth, mid, axes, angle * 180 / M_PI, 0, 360, 255, cv::FILLED);
  }
  // Pixel noise on the plant as well.
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (truth.at<uint8_t>(y, x) == 0) continue;
      cv::Vec3b& p = plant.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uint8_t>(p[c] + noise * (2 * rng.Uniform() - 1));
    }
  }
  out.bgr = plant;
  out.truth = Mask(width, height);
  std::copy(truth.data, truth.data + static_cast<size_t>(width) * height, out.truth.pixels.begin());
  return out;
}

}  // namespace plantnerf::testing

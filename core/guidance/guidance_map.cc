#include "core/guidance/guidance_map.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf::guidance {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Polar {
  cv::Point2d centre;
  double radius;
  double min_el, max_el;
  cv::Point Map(double azimuth_deg, double elevation_deg) const {
    const double el = std::clamp(elevation_deg, min_el, max_el);
    const double r = radius * (max_el - el) / (max_el - min_el);
    return cv::Point(static_cast<int>(std::lround(centre.x + r * std::cos(azimuth_deg * kDeg))),
                     static_cast<int>(std::lround(centre.y - r * std::sin(azimuth_deg * kDeg))));
  }
};

enum class Panel { kCoverage, kMcDropout, kAleatoric };

double PanelValue(const GuidanceBin& b, Panel panel) {
  switch (panel) {
    case Panel::kCoverage: return b.uncertainty.coverage_deg;
    case Panel::kMcDropout: return b.uncertainty.mean_u_ep;
    case Panel::kAleatoric: break;
  }
  return b.uncertainty.mean_u_al;
}

std::string PanelTitle(Panel panel, bool ranked) {
  switch (panel) {
    case Panel::kCoverage: return "coverage angle: film more where bright";
    case Panel::kMcDropout: return ranked ? "U_ep: film more views where bright" : "MC-Dropout U_ep (not ranked)";
    case Panel::kAleatoric: break;
  }
  return "U_al: improve light / slow down where bright";
}

// One polar map; `ranked` outlines the top-k bins (the panel of the ranking score).
void DrawPanel(cv::Mat& img, int x0, int size, const Guidance& g, const GuidanceScene& scene,
               const GuidanceOptions& o, Panel panel, bool ranked) {
  const std::string title = PanelTitle(panel, ranked);
  Polar polar{cv::Point2d(x0 + size / 2.0, size / 2.0 + 10), size * 0.38, o.min_elevation_deg, o.max_elevation_deg};
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& b : g.bins) {
    const double v = PanelValue(b, panel);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(hi > lo)) hi = lo + 1e-12;
  const double az_step = 360.0 / o.azimuth_bins;
  const double el_step = (o.max_elevation_deg - o.min_elevation_deg) / o.elevation_bins;
  auto sector = [&](const GuidanceBin& b) {
    std::vector<cv::Point> poly;
    const double a0 = b.azimuth_index * az_step, a1 = a0 + az_step;
    const double e0 = o.min_elevation_deg + b.elevation_index * el_step, e1 = e0 + el_step;
    for (int s = 0; s <= 12; ++s) poly.push_back(polar.Map(a0 + (a1 - a0) * s / 12, e0));
    for (int s = 12; s >= 0; --s) poly.push_back(polar.Map(a0 + (a1 - a0) * s / 12, e1));
    return poly;
  };
  for (const auto& b : g.bins) {
    const double v = PanelValue(b, panel);
    const Rgb8 c = ColormapColor(Colormap::kViridis, (v - lo) / (hi - lo));
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{sector(b)}, cv::Scalar(c[2], c[1], c[0]), cv::LINE_AA);
    cv::polylines(img, std::vector<std::vector<cv::Point>>{sector(b)}, true, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  }
  if (ranked) {
    for (int r = 0; r < std::min<int>(o.top_k, g.ranking.size()); ++r) {
      const GuidanceBin& b = g.bins[g.ranking[r]];
      cv::polylines(img, std::vector<std::vector<cv::Point>>{sector(b)}, true, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
      const cv::Point p = polar.Map(b.azimuth_deg, b.elevation_deg);
      cv::putText(img, std::to_string(r + 1), p + cv::Point(-5, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
    }
  }
  for (const auto& c : scene.training_centers_in_world) {
    double az, el;
    DirectionAngles(scene.up_in_world, c - scene.plant_center_in_world, &az, &el);
    const cv::Point p = polar.Map(az, el);
    cv::circle(img, p, 4, cv::Scalar(0, 0, 0), -1, cv::LINE_AA);
    cv::circle(img, p, 3, cv::Scalar(255, 255, 255), -1, cv::LINE_AA);
  }
  for (int a = 0; a < 360; a += 90) {
    const cv::Point p = polar.Map(a, o.min_elevation_deg - 0.12 * (o.max_elevation_deg - o.min_elevation_deg));
    cv::putText(img, fmt::format("{}", a), p + cv::Point(-10, 5), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(img, title, cv::Point(x0 + 8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, fmt::format("range {:.3g} .. {:.3g}{}", lo, hi, panel == Panel::kCoverage ? " deg" : ""), cv::Point(x0 + 8, size - 24),
              cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, fmt::format("centre: elevation {:.0f} deg, rim: {:.0f} deg; dots: cameras",
                               o.max_elevation_deg, o.min_elevation_deg),
              cv::Point(x0 + 8, size - 8), cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

}  // namespace

Rgb8Image DrawGuidanceMap(const Guidance& guidance, const GuidanceScene& scene,
                          const GuidanceOptions& options, int size) {
  THROW_CHECK_GE(size, 128);
  THROW_CHECK(!guidance.bins.empty());
  const bool coverage = guidance.ranking_score == "coverage_deg";
  const bool measured = guidance.median_coverage_deg >= 0;
  std::vector<Panel> panels;
  if (measured) panels.push_back(Panel::kCoverage);
  panels.push_back(Panel::kMcDropout);
  panels.push_back(Panel::kAleatoric);
  cv::Mat img(size, static_cast<int>(panels.size()) * size, CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t i = 0; i < panels.size(); ++i) {
    const bool ranked = (panels[i] == Panel::kCoverage) == coverage && panels[i] != Panel::kAleatoric;
    DrawPanel(img, static_cast<int>(i) * size, size, guidance, scene, options, panels[i], ranked);
  }
  Rgb8Image out;
  out.width = img.cols;
  out.height = img.rows;
  out.rgb.resize(static_cast<size_t>(img.cols) * img.rows * 3);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b bgr = img.at<cv::Vec3b>(y, x);
      const size_t i = (static_cast<size_t>(y) * img.cols + x) * 3;
      out.rgb[i] = bgr[2];
      out.rgb[i + 1] = bgr[1];
      out.rgb[i + 2] = bgr[0];
    }
  }
  return out;
}

void WriteGuidanceMap(const std::filesystem::path& path, const Guidance& guidance,
                      const GuidanceScene& scene, const GuidanceOptions& options, int size) {
  const Rgb8Image rgb = DrawGuidanceMap(guidance, scene, options, size);
  cv::Mat bgr(rgb.height, rgb.width, CV_8UC3);
  for (int y = 0; y < rgb.height; ++y) {
    for (int x = 0; x < rgb.width; ++x) {
      const Rgb8 c = rgb.at(x, y);
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(c[2], c[1], c[0]);
    }
  }
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", bgr, bytes)) throw UserError(path.string(), "could not encode the guidance PNG");
  WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace plantnerf::guidance

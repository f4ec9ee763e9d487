#include "core/masks/segmentation.h"

#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/check.h"

namespace plantnerf::masks {
namespace {

// Plant where value > threshold (NaN: background).
Mask ThresholdValues(const std::vector<float>& values, int width, int height, double threshold) {
  Mask mask(width, height);
  for (size_t i = 0; i < values.size(); ++i) {
    mask.pixels[i] = values[i] > threshold ? 255 : 0;  // NaN compares false
  }
  return mask;
}

cv::Mat AsBgr(const cv::Mat& image) {
  THROW_CHECK(image.depth() == CV_8U && (image.channels() == 3 || image.channels() == 4));
  if (image.channels() == 3) return image;
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  return bgr;
}

// Adds to `mask` the pixels above `weak` whose 8-connected region of such pixels holds a pixel
// of `mask`.
void GrowByHysteresis(const std::vector<float>& values, double weak, Mask* mask) {
  const Mask weak_mask = ThresholdValues(values, mask->width, mask->height, weak);
  cv::Mat w(mask->height, mask->width, CV_8UC1, const_cast<uint8_t*>(weak_mask.pixels.data()));
  cv::Mat labels;
  const int n = cv::connectedComponents(w, labels, 8, CV_32S);
  std::vector<uint8_t> keep(static_cast<size_t>(n), 0);
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (mask->pixels[static_cast<size_t>(y) * mask->width + x]) keep[static_cast<size_t>(l[x])] = 1;
    }
  }
  keep[0] = 0;
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (keep[static_cast<size_t>(l[x])]) mask->pixels[static_cast<size_t>(y) * mask->width + x] = 255;
    }
  }
}

// One method's candidate: Otsu on `values`, threshold, clean-up, and whether it is plausible.
struct Candidate {
  SegmentationResult result;
  bool plausible = false;
};

// `min_level`: the least mean value of the upper (plant) class; -inf: any.
// `cap`: the threshold is at most this (the background's noise floor; +inf: no cap).
Candidate Evaluate(const std::string& method, const std::vector<float>& values, int width,
                   int height, double min_contrast, double min_level, const MaskOptions& options,
                   double cap = std::numeric_limits<double>::infinity()) {
  Candidate c;
  c.result.method = method;
  const OtsuResult otsu = options.midpoint_threshold ? MidpointThreshold(values, OtsuThreshold(values))
                                                     : OtsuThreshold(values);
  if (!otsu.ok) {
    c.result.note = method + ": the image has one value only";
    return c;
  }
  c.result.threshold = std::min(otsu.threshold, cap);
  c.result.contrast = otsu.mean_above - otsu.mean_below;
  c.result.mask = ThresholdValues(values, width, height, c.result.threshold);
  if (options.hysteresis > 0) {
    const double weak = c.result.threshold - options.hysteresis * (c.result.threshold - otsu.mean_below);
    GrowByHysteresis(values, weak, &c.result.mask);
  }
  CleanUpMask(&c.result.mask, options.morph_radius_px, options.min_component_fraction);
  c.result.plant_fraction = PlantFraction(c.result.mask);
  if (c.result.contrast < min_contrast) {
    c.result.note = fmt::format("{}: class contrast {:.3g} < {:.3g}", method, c.result.contrast,
                                min_contrast);
  } else if (otsu.mean_above < min_level) {
    c.result.note = fmt::format("{}: plant class mean {:.3g} < {:.3g} (not greener than grey)",
                                method, otsu.mean_above, min_level);
  } else if (c.result.plant_fraction < options.min_plant_fraction) {
    c.result.note = fmt::format("{}: plant fraction {:.3g} < {:.3g}", method,
                                c.result.plant_fraction, options.min_plant_fraction);
  } else if (c.result.plant_fraction > options.max_plant_fraction) {
    c.result.note = fmt::format("{}: plant fraction {:.3g} > {:.3g}", method,
                                c.result.plant_fraction, options.max_plant_fraction);
  } else {
    c.plausible = true;
  }
  return c;
}

// The counts and sums of the finite values at or below `threshold` and above it.
struct ClassSums {
  double n_below = 0, n_above = 0, s_below = 0, s_above = 0;
};
ClassSums SplitAt(const std::vector<float>& values, double threshold) {
  ClassSums c;
  for (float v : values) {
    if (!std::isfinite(v)) continue;
    if (v > threshold) {
      c.n_above += 1;
      c.s_above += v;
    } else {
      c.n_below += 1;
      c.s_below += v;
    }
  }
  return c;
}

}  // namespace

OtsuResult OtsuThreshold(const std::vector<float>& values, int bins) {
  THROW_CHECK(bins >= 2);
  OtsuResult out;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (float v : values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(hi > lo)) return out;
  const double width = (static_cast<double>(hi) - lo) / bins;
  std::vector<double> hist(bins, 0.0);
  for (float v : values) {
    if (!std::isfinite(v)) continue;
    const int b = std::min(bins - 1, static_cast<int>((v - lo) / width));
    hist[b] += 1;
  }
  double total = 0, sum = 0;
  for (int b = 0; b < bins; ++b) {
    total += hist[b];
    sum += hist[b] * (lo + (b + 0.5) * width);
  }
  const double mean = sum / total;
  double var_total = 0;
  for (int b = 0; b < bins; ++b) {
    const double d = lo + (b + 0.5) * width - mean;
    var_total += hist[b] * d * d;
  }
  var_total /= total;
  double w0 = 0, s0 = 0, best = -1;
  int best_k = 0;
  for (int k = 0; k < bins - 1; ++k) {
    w0 += hist[k];
    s0 += hist[k] * (lo + (k + 0.5) * width);
    const double w1 = total - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double m0 = s0 / w0, m1 = (sum - s0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1) / (total * total);
    if (between > best) {
      best = between;
      best_k = k;
    }
  }
  out.threshold = lo + (best_k + 1) * width;
  // The class means from the values themselves (not the bin centres).
  const ClassSums c = SplitAt(values, out.threshold);
  out.mean_below = c.n_below > 0 ? c.s_below / c.n_below : out.threshold;
  out.mean_above = c.n_above > 0 ? c.s_above / c.n_above : out.threshold;
  out.separability = var_total > 0 ? std::clamp(best / var_total, 0.0, 1.0) : 0.0;
  out.ok = true;
  return out;
}

OtsuResult MidpointThreshold(const std::vector<float>& values, const OtsuResult& start) {
  if (!start.ok) return start;
  OtsuResult out = start;
  const double range = std::max(1e-12, std::abs(start.mean_above - start.mean_below));
  for (int step = 0; step < 50; ++step) {
    const ClassSums c = SplitAt(values, out.threshold);
    if (c.n_below == 0 || c.n_above == 0) break;
    out.mean_below = c.s_below / c.n_below;
    out.mean_above = c.s_above / c.n_above;
    const double next = 0.5 * (out.mean_below + out.mean_above);
    const bool done = std::abs(next - out.threshold) < 1e-6 * range;
    out.threshold = next;
    if (done) break;
  }
  return out;
}

std::vector<float> ColourIndex(const cv::Mat& image, const std::string& method, double dark_level) {
  THROW_CHECK(method == "exg" || method == "exg_exr");
  const cv::Mat bgr = AsBgr(image);
  const bool exr = method == "exg_exr";
  std::vector<float> out(static_cast<size_t>(bgr.rows) * bgr.cols);
  const float dark_sum = static_cast<float>(3.0 * 255.0 * dark_level);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const float b = row[x][0], g = row[x][1], r = row[x][2];
      const float s = r + g + b;
      float v = std::numeric_limits<float>::quiet_NaN();
      if (s > dark_sum && s > 0) {
        const float rn = r / s, gn = g / s, bn = b / s;
        v = exr ? 3.0f * gn - 2.4f * rn - bn : 2.0f * gn - rn - bn;
      }
      out[static_cast<size_t>(y) * bgr.cols + x] = v;
    }
  }
  return out;
}

std::vector<float> BorderDistance(const cv::Mat& image, double border_fraction, double noise_k,
                                  double* noise_floor) {
  const cv::Mat bgr = AsBgr(image);
  const int w = bgr.cols, h = bgr.rows;
  const int band = std::clamp(static_cast<int>(std::lround(border_fraction * std::min(w, h))), 2,
                              std::max(1, std::min(w, h) / 2));
  std::vector<uint8_t> channel[3];
  for (int y = 0; y < h; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    const bool edge_row = y < band || y >= h - band;
    for (int x = 0; x < w; ++x) {
      if (!edge_row && x >= band && x < w - band) continue;
      for (int c = 0; c < 3; ++c) channel[c].push_back(row[x][c]);
    }
  }
  float median[3];
  for (int c = 0; c < 3; ++c) {
    auto mid = channel[c].begin() + channel[c].size() / 2;
    std::nth_element(channel[c].begin(), mid, channel[c].end());
    median[c] = *mid / 255.0f;
  }
  std::vector<float> out(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < w; ++x) {
      float d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const float d = row[x][c] / 255.0f - median[c];
        d2 += d * d;
      }
      out[static_cast<size_t>(y) * w + x] = std::sqrt(d2);
    }
  }
  if (noise_floor != nullptr) {
    *noise_floor = 0;
    if (noise_k > 0) {
      std::vector<float> band_d;
      for (int y = 0; y < h; ++y) {
        const bool edge_row = y < band || y >= h - band;
        for (int x = 0; x < w; ++x) {
          if (edge_row || x < band || x >= w - band) band_d.push_back(out[static_cast<size_t>(y) * w + x]);
        }
      }
      auto mid = band_d.begin() + band_d.size() / 2;
      std::nth_element(band_d.begin(), mid, band_d.end());
      const float median = *mid;
      for (float& d : band_d) d = std::abs(d - median);
      std::nth_element(band_d.begin(), mid, band_d.end());
      *noise_floor = median + noise_k * 1.4826 * std::max(*mid, 1.0f / 255.0f);
    }
  }
  return out;
}

void CleanUpMask(Mask* mask, int radius_px, double min_component_fraction) {
  if (mask->empty()) return;
  cv::Mat m(mask->height, mask->width, CV_8UC1, mask->pixels.data());
  if (radius_px > 0) {
    const cv::Mat disc = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(2 * radius_px + 1, 2 * radius_px + 1));
    // No opening: it would cut the thin stems; specks go with the small regions below.
    cv::morphologyEx(m, m, cv::MORPH_CLOSE, disc);
  }
  if (min_component_fraction > 0) {
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8, CV_32S);
    const double min_area = min_component_fraction * mask->width * mask->height;
    std::vector<uint8_t> keep(n, 0);
    for (int i = 1; i < n; ++i) keep[i] = stats.at<int>(i, cv::CC_STAT_AREA) >= min_area;
    for (int y = 0; y < m.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      uint8_t* row = m.ptr<uint8_t>(y);
      for (int x = 0; x < m.cols; ++x) row[x] = keep[l[x]] ? 255 : 0;
    }
  }
}

SegmentationResult SegmentImage(const cv::Mat& image, const MaskOptions& options) {
  const int w = image.cols, h = image.rows;
  std::vector<std::string> notes;
  const auto finish = [&](Candidate c) {
    notes.push_back(c.result.note);
    c.result.note.clear();
    for (const std::string& n : notes) {
      if (!n.empty()) c.result.note += (c.result.note.empty() ? "" : "; ") + n;
    }
    return c.result;
  };
  const auto index = [&](const std::string& method) {
    // A grey pixel's index: 0 for ExG, 3/3 − 2.4/3 − 1/3 for ExG − ExR.
    const double grey = method == "exg" ? 0.0 : (3.0 - 2.4 - 1.0) / 3.0;
    return Evaluate(method, ColourIndex(image, method, options.dark_level), w, h,
                    options.min_index_contrast, grey + options.min_plant_index, options);
  };
  double border_floor = 0;  // the border band's noise floor (set by border())
  const auto border = [&]() {
    const std::vector<float> d =
        BorderDistance(image, options.border_fraction, options.border_noise_k, &border_floor);
    return Evaluate("border", d, w, h, options.min_border_contrast,
                    -std::numeric_limits<double>::infinity(), options,
                    options.border_noise_k > 0 ? border_floor : std::numeric_limits<double>::infinity());
  };
  std::vector<Candidate> tried;
  if (options.method == "best") {
    // A plain backdrop (a scanner's black cloth, a studio wall): the border model sees every
    // organ, green or not. Otherwise the colour index first, the border model as the fallback.
    Candidate b = border();
    if (b.plausible && options.border_noise_k > 0 && border_floor <= options.plain_border_level) {
      b.result.note = fmt::format("plain border (noise floor {:.3g} ≤ {:.3g})", border_floor,
                                  options.plain_border_level);
      return finish(std::move(b));
    }
    tried.push_back(index("exg"));
    tried.push_back(std::move(b));
  } else if (options.method == "border") {
    tried.push_back(border());
  } else {
    tried.push_back(index(options.method));
  }
  for (Candidate& c : tried) {
    if (c.plausible) return finish(std::move(c));
    notes.push_back(c.result.note);
  }
  Candidate none;
  none.result.mask = Mask(w, h);
  none.result.method = "none";
  return finish(std::move(none));
}

}  // namespace plantnerf::masks

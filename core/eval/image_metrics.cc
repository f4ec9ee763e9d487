#include "core/eval/image_metrics.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/util/check.h"

namespace plantnerf::eval {

namespace {

void RequireSameShape(const ImageView& a, const ImageView& b, const char* where) {
  auto consistent = [](const ImageView& v) {
    return v.width > 0 && v.height > 0 && v.channels > 0 &&
           v.pixels.size() == static_cast<size_t>(v.width) * v.height * v.channels;
  };
  if (!consistent(a) || !consistent(b)) {
    throw UserError(
        where, "image buffer does not match its size",
        fmt::format("{}x{}x{} with {} values", a.width, a.height, a.channels, a.pixels.size()),
        "width·height·channels values");
  }
  if (a.width != b.width || a.height != b.height || a.channels != b.channels) {
    throw UserError(where, "images have different shapes",
                    fmt::format("{}x{}x{} vs {}x{}x{}", a.width, a.height, a.channels, b.width,
                                b.height, b.channels),
                    "equal shapes");
  }
}

// 1-D normalised Gaussian (the 2-D window is its outer product).
std::vector<double> Gaussian1d(int size, double sigma) {
  std::vector<double> w(size);
  const int r = size / 2;
  double sum = 0.0;
  for (int i = 0; i < size; ++i) {
    w[i] = std::exp(-0.5 * (i - r) * (i - r) / (sigma * sigma));
    sum += w[i];
  }
  for (double& v : w) v /= sum;
  return w;
}

// Separable 'valid' filtering of a single-channel plane (width × height) by w ⊗ w.
std::vector<double> FilterValid(const std::vector<double>& plane, int width, int height,
                                const std::vector<double>& w) {
  const int k = static_cast<int>(w.size());
  const int out_w = width - k + 1;
  const int out_h = height - k + 1;
  std::vector<double> rows(static_cast<size_t>(out_w) * height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < out_w; ++x) {
      double s = 0.0;
      for (int i = 0; i < k; ++i) s += w[i] * plane[static_cast<size_t>(y) * width + x + i];
      rows[static_cast<size_t>(y) * out_w + x] = s;
    }
  }
  std::vector<double> out(static_cast<size_t>(out_w) * out_h);
  for (int y = 0; y < out_h; ++y) {
    for (int x = 0; x < out_w; ++x) {
      double s = 0.0;
      for (int i = 0; i < k; ++i) s += w[i] * rows[static_cast<size_t>(y + i) * out_w + x];
      out[static_cast<size_t>(y) * out_w + x] = s;
    }
  }
  return out;
}

}  // namespace

bool SsimOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (window_size < 1 || window_size % 2 == 0) {
    return fail(fmt::format("window_size must be odd and >= 1, got {}", window_size));
  }
  if (!(sigma > 0.0)) return fail(fmt::format("sigma must be > 0, got {}", sigma));
  if (!(k1 > 0.0) || !(k2 > 0.0)) return fail("k1 and k2 must be > 0");
  if (!(data_range > 0.0)) return fail(fmt::format("data_range must be > 0, got {}", data_range));
  return true;
}

double MeanSquaredError(const ImageView& a, const ImageView& b, const char* where) {
  RequireSameShape(a, b, where);
  double sum = 0.0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    const double d = static_cast<double>(a.pixels[i]) - b.pixels[i];
    sum += d * d;
  }
  return sum / static_cast<double>(a.pixels.size());
}

double Psnr(const ImageView& a, const ImageView& b, double max_value) {
  THROW_CHECK_GT(max_value, 0.0);
  const double mse = MeanSquaredError(a, b, "PSNR");
  if (mse == 0.0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(max_value * max_value / mse);
}

double Ssim(const ImageView& a, const ImageView& b, const SsimOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("SSIM options", error);
  RequireSameShape(a, b, "SSIM");
  const int k = options.window_size;
  if (a.width < k || a.height < k) {
    throw UserError("SSIM", "image smaller than the SSIM window",
                    fmt::format("{}x{}", a.width, a.height), fmt::format("at least {}x{}", k, k));
  }
  const std::vector<double> w = Gaussian1d(k, options.sigma);
  const double c1 = std::pow(options.k1 * options.data_range, 2);
  const double c2 = std::pow(options.k2 * options.data_range, 2);
  const size_t plane_size = static_cast<size_t>(a.width) * a.height;
  double total = 0.0;
  size_t count = 0;
  for (int c = 0; c < a.channels; ++c) {
    std::vector<double> x(plane_size), y(plane_size), xx(plane_size), yy(plane_size),
        xy(plane_size);
    for (size_t i = 0; i < plane_size; ++i) {
      x[i] = a.pixels[i * a.channels + c];
      y[i] = b.pixels[i * b.channels + c];
      xx[i] = x[i] * x[i];
      yy[i] = y[i] * y[i];
      xy[i] = x[i] * y[i];
    }
    const std::vector<double> mx = FilterValid(x, a.width, a.height, w);
    const std::vector<double> my = FilterValid(y, a.width, a.height, w);
    const std::vector<double> mxx = FilterValid(xx, a.width, a.height, w);
    const std::vector<double> myy = FilterValid(yy, a.width, a.height, w);
    const std::vector<double> mxy = FilterValid(xy, a.width, a.height, w);
    for (size_t i = 0; i < mx.size(); ++i) {
      const double vx = mxx[i] - mx[i] * mx[i];
      const double vy = myy[i] - my[i] * my[i];
      const double cxy = mxy[i] - mx[i] * my[i];
      total += ((2 * mx[i] * my[i] + c1) * (2 * cxy + c2)) /
               ((mx[i] * mx[i] + my[i] * my[i] + c1) * (vx + vy + c2));
    }
    count += mx.size();
  }
  return total / static_cast<double>(count);
}

}  // namespace plantnerf::eval

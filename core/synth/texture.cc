#include "core/synth/texture.h"

#include <algorithm>
#include <cmath>

#include "core/util/rng.h"

namespace plantnerf::synth {
namespace {

// Value noise on an integer lattice, smoothly interpolated; periodic with period `period`.
class ValueNoise {
 public:
  ValueNoise(int period, uint64_t seed) : period_(period), values_(period * period) {
    Rng rng(seed);
    for (float& v : values_) v = rng.Uniform();
  }
  double At(double x, double y) const {
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
    auto v = [&](int i, int j) {
      i = ((i % period_) + period_) % period_;
      j = ((j % period_) + period_) % period_;
      return static_cast<double>(values_[j * period_ + i]);
    };
    const double a = v(x0, y0) + sx * (v(x0 + 1, y0) - v(x0, y0));
    const double b = v(x0, y0 + 1) + sx * (v(x0 + 1, y0 + 1) - v(x0, y0 + 1));
    return a + sy * (b - a);
  }

 private:
  int period_;
  std::vector<float> values_;
};

}  // namespace

Eigen::Vector3f RgbTexture::Sample(const Eigen::Vector2f& uv) const {
  if (width <= 0 || height <= 0) return Eigen::Vector3f::Ones();
  const int i = std::clamp(static_cast<int>(uv.x() * width), 0, width - 1);
  const int j = std::clamp(static_cast<int>(uv.y() * height), 0, height - 1);
  const uint8_t* p = &rgb[(static_cast<size_t>(j) * width + i) * 3];
  return Eigen::Vector3f(p[0], p[1], p[2]) / 255.0f;
}

RgbTexture MakePlantAtlas(int size, uint64_t seed) {
  RgbTexture tex;
  tex.width = size;
  tex.height = size;
  tex.rgb.resize(static_cast<size_t>(size) * size * 3);
  const ValueNoise coarse(16, DeriveSeed(seed, 1));
  const ValueNoise fine(64, DeriveSeed(seed, 2));
  for (int j = 0; j < size; ++j) {
    for (int i = 0; i < size; ++i) {
      const double u = (i + 0.5) / size, v = (j + 0.5) / size;
      double level = 0.8;
      Eigen::Vector3d tint(1, 1, 1);
      const double n1 = coarse.At(u * 16, v * 16) - 0.5;
      const double n2 = fine.At(u * 64, v * 64) - 0.5;
      if (u < 0.5) {
        const double a = std::clamp((u - 0.25) / 0.24, -1.0, 1.0);  // across
        const double s = std::clamp((v - 0.01) / 0.98, 0.0, 1.0);   // along
        // Midrib: a bright, slightly yellow line along a = 0, thinning toward the tip.
        const double midrib_w = 0.045 * (1.0 - 0.6 * s);
        const double midrib = std::exp(-0.5 * (a / midrib_w) * (a / midrib_w));
        // Lateral veins: lines running out from the midrib toward the tip.
        const double phase = (s - 0.45 * std::abs(a)) * 9.0;
        const double d = std::abs(phase - std::round(phase));
        const double lateral = std::exp(-0.5 * (d / 0.07) * (d / 0.07)) * (1.0 - 0.5 * std::abs(a));
        level = 0.78 + 0.22 * midrib + 0.1 * lateral + 0.12 * n1 + 0.06 * n2;
        tint = Eigen::Vector3d(1.0 + 0.1 * midrib, 1.0 + 0.05 * midrib, 1.0 - 0.05 * midrib);
      } else {
        level = 0.8 + 0.1 * n1 + 0.14 * n2;
      }
      for (int c = 0; c < 3; ++c) {
        const double value = std::clamp(level * tint[c], 0.0, 1.0);
        tex.rgb[(static_cast<size_t>(j) * size + i) * 3 + c] =
            static_cast<uint8_t>(std::lround(value * 255.0));
      }
    }
  }
  return tex;
}

}  // namespace plantnerf::synth

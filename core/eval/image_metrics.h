// Image quality metrics: PSNR and SSIM (Wang, Bovik, Sheikh, Simoncelli 2004), on float images.
// Definitions are repeated in docs/metrics.md.
#pragma once

#include <span>
#include <string>

namespace plantnerf::eval {

// A read-only float image: interleaved channels, row-major (pixels[(y·width + x)·channels + c]).
struct ImageView {
  std::span<const float> pixels;  // width · height · channels values
  int width = 0;                  // pixels per row
  int height = 0;                 // rows
  int channels = 0;               // 1 (grey) or 3 (RGB), any ≥ 1 works
};

// Mean squared error over all pixels and channels. Images must have equal, consistent shapes
// (UserError naming `where` otherwise).
double MeanSquaredError(const ImageView& a, const ImageView& b, const char* where = "image");

// PSNR = 10·log10(max_value² / MSE) in dB; +∞ for identical images. max_value is the data range
// (1 for colours in [0, 1]).
double Psnr(const ImageView& a, const ImageView& b, double max_value = 1.0);

// SSIM options; the defaults are the reference implementation's (Wang et al. 2004, ssim.m).
struct SsimOptions {
  int window_size = 11;     // Gaussian window side, odd
  double sigma = 1.5;       // Gaussian window standard deviation (pixels)
  double k1 = 0.01;         // C1 = (k1·L)²
  double k2 = 0.03;         // C2 = (k2·L)²
  double data_range = 1.0;  // L, the dynamic range of the values

  // True when the options are usable; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// Mean SSIM. For each channel separately and each window position fully inside the image
// ("valid" filtering, as ssim.m with filter2(…, 'valid')), with the normalised Gaussian window w:
//   μ_x = Σ w x, σ_x² = Σ w x² − μ_x², σ_xy = Σ w x y − μ_x μ_y,
//   SSIM = ((2 μ_x μ_y + C1)(2 σ_xy + C2)) / ((μ_x² + μ_y² + C1)(σ_x² + σ_y² + C2)),
// averaged over all positions and channels. 1 for identical images. Images smaller than the
// window are a UserError.
double Ssim(const ImageView& a, const ImageView& b, const SsimOptions& options = {});

}  // namespace plantnerf::eval

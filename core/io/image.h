// Images as float arrays. Pixel values are stored as they are in the file, divided by the
// type's maximum (8-bit /255, 16-bit /65535, float as is): no gamma or colour-space change.
// Channel order is RGB(A) (OpenCV's BGR is swapped on load and save). Pixel (x, y) is column x,
// row y; its centre is at continuous pixel coordinate (x + 0.5, y + 0.5) (see camera.h).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <vector>

#include "core/util/check.h"

namespace plantnerf {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;           // 1 (grey), 3 (RGB) or 4 (RGBA)
  std::vector<float> pixels;  // row-major, interleaved: index ((y * width) + x) * channels + c

  Image() = default;
  // A zero-filled image.
  Image(int width, int height, int channels)
      : width(width), height(height), channels(channels),
        pixels(static_cast<size_t>(width) * height * channels, 0.0f) {}

  bool empty() const { return pixels.empty(); }
  float& at(int x, int y, int c) { return pixels[(static_cast<size_t>(y) * width + x) * channels + c]; }
  float at(int x, int y, int c) const {
    return pixels[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  // The first three channels at (x, y) (grey is replicated).
  Eigen::Vector3f rgb(int x, int y) const {
    if (channels < 3) return Eigen::Vector3f::Constant(at(x, y, 0));
    return {at(x, y, 0), at(x, y, 1), at(x, y, 2)};
  }
};

// Width and height of an image file.
struct ImageSize {
  int width = 0;
  int height = 0;
  bool operator==(const ImageSize&) const = default;
};

// Loads an image file (PNG, JPEG, TIFF, EXR, … anything OpenCV decodes; 8-bit, 16-bit or float;
// 1, 3 or 4 channels; EXIF orientation is IGNORED, as COLMAP and instant-ngp do). With
// downscale d > 1 the image is resized with area averaging to ScaledSize(w, 1/d) ×
// ScaledSize(h, 1/d), the size Camera::Scaled(1.0 / d) expects.
// Throws UserError naming the path when the file is missing, unreadable or cannot be decoded.
Image LoadImage(const std::filesystem::path& path, int downscale = 1);

// The size of an image file without decoding the pixels when possible (PNG and JPEG headers are
// parsed; other formats are decoded). Throws UserError like LoadImage.
ImageSize ReadImageSize(const std::filesystem::path& path);

// Saves an image atomically. The format follows the extension: .png, .jpg/.jpeg → 8-bit (values
// clamped to [0,1] and rounded); .tif/.tiff/.exr → 32-bit float, values kept exactly.
// 1, 3 or 4 channels. Throws UserError for an unknown extension or a failed write.
void SaveImage(const std::filesystem::path& path, const Image& image, int jpeg_quality = 95);

// Area-average downscale by an integer factor, to the same size LoadImage(path, factor) gives.
Image DownscaleImage(const Image& image, int factor);

}  // namespace plantnerf

#include "core/io/image.h"
#include "core/io/image_limits.h"

#include <fmt/format.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "core/geometry/camera.h"
#include "core/util/file.h"

namespace plantnerf {
namespace fs = std::filesystem;

namespace {

// OpenCV 4.x refuses EXR unless this is set before the codec is first used.
const bool kExrEnabled = [] {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", /*overwrite=*/0);
  return true;
}();

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

void RequireImageFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw UserError(path.string(), "image file not found");
  if (!fs::is_regular_file(path, ec)) throw UserError(path.string(), "image path is not a file");
}

cv::Mat ReadMat(const fs::path& path) {
  (void)kExrEnabled;
  RequireImageFile(path);
  cv::Mat mat;
  try {
    mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    throw UserError(path.string(), "cannot decode image", e.what());
  }
  if (mat.empty()) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw UserError(path.string(), "cannot open image file (permission denied?)");
    throw UserError(path.string(), "cannot decode image (corrupt, truncated or unsupported format)");
  }
  return mat;
}

std::atomic<int64_t> g_max_image_pixels{kDefaultMaxImagePixels};

// The size in a PNG or JPEG header (nullopt: another format or a header we cannot parse).
std::optional<ImageSize> HeaderImageSize(const fs::path& path);

}  // namespace

void SetMaxImagePixels(int64_t max_pixels) {
  g_max_image_pixels.store(max_pixels > 0 ? max_pixels : kDefaultMaxImagePixels);
}

int64_t MaxImagePixels() { return g_max_image_pixels.load(); }

void CheckImagePixels(const fs::path& path, const ImageSize& size) {
  const int64_t pixels = static_cast<int64_t>(size.width) * size.height;
  if (size.width <= 0 || size.height <= 0) {
    throw UserError(path.string(), "image header declares an empty size",
                    fmt::format("{}x{}", size.width, size.height), "a positive width and height");
  }
  if (pixels > MaxImagePixels()) {
    throw UserError(path.string(),
                    fmt::format("image is too large to decode: its header declares {}x{} = {:.1f} "
                                "megapixels (~{:.1f} GB as float RGB)",
                                size.width, size.height, pixels * 1e-6, pixels * 12e-9),
                    "", fmt::format("at most {:.0f} megapixels per frame (--max-image-pixels)",
                                    MaxImagePixels() * 1e-6));
  }
}

Image LoadImage(const fs::path& path, int downscale) {
  if (downscale < 1) throw UserError("--downscale", "must be ≥ 1", std::to_string(downscale));
  // Read the header first: a small file may declare 20000x20000 (a decompression bomb).
  RequireImageFile(path);
  if (const std::optional<ImageSize> size = HeaderImageSize(path)) CheckImagePixels(path, *size);
  cv::Mat mat = ReadMat(path);
  CheckImagePixels(path, {mat.cols, mat.rows});
  const int channels = mat.channels();
  if (channels != 1 && channels != 3 && channels != 4) {
    throw UserError(path.string(), "unsupported number of channels", std::to_string(channels),
                    "1, 3 or 4");
  }
  double scale = 1.0;
  switch (mat.depth()) {
    case CV_8U: scale = 1.0 / 255.0; break;
    case CV_16U: scale = 1.0 / 65535.0; break;
    case CV_32F: scale = 1.0; break;
    case CV_64F: scale = 1.0; break;
    default:
      throw UserError(path.string(), "unsupported pixel type", std::to_string(mat.depth()),
                      "8-bit, 16-bit or float");
  }
  if (channels == 3) cv::cvtColor(mat, mat, cv::COLOR_BGR2RGB);
  if (channels == 4) cv::cvtColor(mat, mat, cv::COLOR_BGRA2RGBA);
  cv::Mat f;
  mat.convertTo(f, CV_MAKETYPE(CV_32F, channels), scale);
  if (downscale > 1) {
    const int w = ScaledSize(f.cols, 1.0 / downscale), h = ScaledSize(f.rows, 1.0 / downscale);
    cv::Mat small;
    cv::resize(f, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    f = small;
  }
  Image image(f.cols, f.rows, channels);
  for (int y = 0; y < f.rows; ++y) {
    const float* row = f.ptr<float>(y);
    std::copy(row, row + static_cast<size_t>(f.cols) * channels,
              image.pixels.begin() + static_cast<size_t>(y) * f.cols * channels);
  }
  return image;
}

namespace {

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

// PNG: 8-byte signature, IHDR chunk with width, height.
std::optional<ImageSize> PngSize(const std::string& head) {
  static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (head.size() < 24 || std::memcmp(head.data(), kSig, 8) != 0) return std::nullopt;
  if (head.compare(12, 4, "IHDR") != 0) return std::nullopt;
  const auto* p = reinterpret_cast<const unsigned char*>(head.data());
  return ImageSize{static_cast<int>(BigEndian32(p + 16)), static_cast<int>(BigEndian32(p + 20))};
}

// JPEG: walk the markers to the first SOFn.
std::optional<ImageSize> JpegSize(std::ifstream& f) {
  unsigned char b[2];
  f.seekg(0);
  if (!f.read(reinterpret_cast<char*>(b), 2) || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;
  while (f) {
    unsigned char m[2];
    if (!f.read(reinterpret_cast<char*>(m), 2)) return std::nullopt;
    if (m[0] != 0xFF) return std::nullopt;
    while (m[1] == 0xFF) {  // fill bytes
      if (!f.read(reinterpret_cast<char*>(&m[1]), 1)) return std::nullopt;
    }
    const unsigned char marker = m[1];
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) continue;
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // EOI / SOS before SOF
    unsigned char len_bytes[2];
    if (!f.read(reinterpret_cast<char*>(len_bytes), 2)) return std::nullopt;
    const int len = (len_bytes[0] << 8) | len_bytes[1];
    if (len < 2) return std::nullopt;
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                     marker != 0xCC;
    if (sof) {
      unsigned char s[5];
      if (len < 7 || !f.read(reinterpret_cast<char*>(s), 5)) return std::nullopt;
      const int h = (s[1] << 8) | s[2], w = (s[3] << 8) | s[4];
      if (w <= 0 || h <= 0) return std::nullopt;
      return ImageSize{w, h};
    }
    f.seekg(len - 2, std::ios::cur);
  }
  return std::nullopt;
}

std::optional<ImageSize> HeaderImageSize(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw UserError(path.string(), "cannot open image file (permission denied?)");
  std::string head(32, '\0');
  f.read(head.data(), head.size());
  head.resize(static_cast<size_t>(f.gcount()));
  if (auto s = PngSize(head)) return *s;
  f.clear();
  if (head.size() >= 2 && static_cast<unsigned char>(head[0]) == 0xFF &&
      static_cast<unsigned char>(head[1]) == 0xD8) {
    if (auto s = JpegSize(f)) return *s;
  }
  return std::nullopt;
}

}  // namespace

ImageSize ReadImageSize(const fs::path& path) {
  RequireImageFile(path);
  if (auto s = HeaderImageSize(path)) {
    CheckImagePixels(path, *s);
    return *s;
  }
  // Anything else (or a header we could not parse): decode it.
  const cv::Mat mat = ReadMat(path);
  return ImageSize{mat.cols, mat.rows};
}

void SaveImage(const fs::path& path, const Image& image, int jpeg_quality) {
  (void)kExrEnabled;
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * image.height * image.channels) {
    throw UserError(path.string(), "cannot save an empty or inconsistent image",
                    fmt::format("{}x{}x{} with {} values", image.width, image.height,
                                image.channels, image.pixels.size()));
  }
  if (image.channels != 1 && image.channels != 3 && image.channels != 4) {
    throw UserError(path.string(), "unsupported number of channels",
                    std::to_string(image.channels), "1, 3 or 4");
  }
  const std::string ext = Lower(path.extension().string());
  bool to_float;
  std::vector<int> params;
  if (ext == ".png") {
    to_float = false;
  } else if (ext == ".jpg" || ext == ".jpeg") {
    to_float = false;
    params = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
  } else if (ext == ".tif" || ext == ".tiff" || ext == ".exr") {
    to_float = true;
    // Deflate: OpenCV's default for float RGB TIFF is lossy SGILOG.
    if (ext != ".exr") params = {cv::IMWRITE_TIFF_COMPRESSION, 8 /*COMPRESSION_ADOBE_DEFLATE*/};
    if (ext == ".exr") params = {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT};
  } else {
    throw UserError(path.string(), "unknown image extension", ext.empty() ? "none" : ext,
                    ".png, .jpg, .jpeg, .tif, .tiff or .exr");
  }
  cv::Mat f(image.height, image.width, CV_MAKETYPE(CV_32F, image.channels),
            const_cast<float*>(image.pixels.data()));
  cv::Mat out;
  if (to_float) {
    out = f.clone();
  } else {
    cv::Mat clamped;
    cv::min(cv::max(f, 0.0), 1.0, clamped);
    clamped.convertTo(out, CV_MAKETYPE(CV_8U, image.channels), 255.0);  // rounds to nearest
  }
  if (image.channels == 3) cv::cvtColor(out, out, cv::COLOR_RGB2BGR);
  if (image.channels == 4) cv::cvtColor(out, out, cv::COLOR_RGBA2BGRA);
  AtomicFile file(path);
  bool ok = false;
  try {
    ok = cv::imwrite(file.temp_path().string(), out, params);
  } catch (const cv::Exception& e) {
    throw UserError(path.string(), "cannot write image", e.what());
  }
  if (!ok) throw UserError(path.string(), "cannot write image (encoder failed)");
  file.Commit();
}

Image DownscaleImage(const Image& image, int factor) {
  THROW_CHECK_GE(factor, 1);
  if (factor == 1) return image;
  cv::Mat f(image.height, image.width, CV_MAKETYPE(CV_32F, image.channels),
            const_cast<float*>(image.pixels.data()));
  const int w = ScaledSize(image.width, 1.0 / factor), h = ScaledSize(image.height, 1.0 / factor);
  cv::Mat small;
  cv::resize(f, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  Image out(w, h, image.channels);
  for (int y = 0; y < h; ++y) {
    const float* row = small.ptr<float>(y);
    std::copy(row, row + static_cast<size_t>(w) * image.channels,
              out.pixels.begin() + static_cast<size_t>(y) * w * image.channels);
  }
  return out;
}

}  // namespace plantnerf

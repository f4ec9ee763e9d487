#include "core/io/mask_io.h"

#include <fmt/format.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/image.h"
#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf {
namespace fs = std::filesystem;
namespace {

constexpr const char* kMaskExtensions[] = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp",
                                           ".webp", ".PNG", ".JPG", ".JPEG", ".TIF", ".TIFF"};

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// Decodes an image file as it is stored (ReadImageSize first refuses decompression bombs).
cv::Mat ReadUnchanged(const fs::path& path, const char* what) {
  if (!IsFile(path)) throw UserError(path.string(), std::string(what) + " file not found");
  (void)ReadImageSize(path);
  cv::Mat mat;
  try {
    mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    throw UserError(path.string(), std::string("cannot decode ") + what, e.what());
  }
  if (mat.empty()) {
    throw UserError(path.string(), std::string("cannot decode ") + what,
                    "", "an image file (PNG, JPEG, TIFF, …)");
  }
  return mat;
}

// Plant where `value` > threshold, one channel of any depth, into 0/255 bytes.
Mask Threshold(const cv::Mat& one_channel, double threshold, bool invert) {
  cv::Mat f;
  one_channel.convertTo(f, CV_32F);
  Mask mask(one_channel.cols, one_channel.rows);
  for (int y = 0; y < f.rows; ++y) {
    const float* row = f.ptr<float>(y);
    for (int x = 0; x < f.cols; ++x) {
      const bool plant = row[x] > threshold;
      mask.pixels[static_cast<size_t>(y) * mask.width + x] = (plant != invert) ? 255 : 0;
    }
  }
  return mask;
}

double DepthMax(int depth) {
  switch (depth) {
    case CV_8U: return 255.0;
    case CV_16U: return 65535.0;
    case CV_8S: return 127.0;
    case CV_16S: return 32767.0;
    default: return 1.0;  // float
  }
}

}  // namespace

double PlantFraction(const Mask& mask) {
  if (mask.pixels.empty()) return 0.0;
  size_t n = 0;
  for (uint8_t v : mask.pixels) n += v != 0;
  return static_cast<double>(n) / static_cast<double>(mask.pixels.size());
}

double MaskIoU(const Mask& a, const Mask& b) {
  THROW_CHECK(a.width == b.width && a.height == b.height);
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    const bool pa = a.pixels[i] != 0, pb = b.pixels[i] != 0;
    inter += pa && pb;
    uni += pa || pb;
  }
  return uni == 0 ? 1.0 : static_cast<double>(inter) / static_cast<double>(uni);
}

fs::path FindMaskFile(const fs::path& dir, const fs::path& image_file) {
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec)) return {};
  const std::string stem = image_file.stem().string();
  for (const char* ext : kMaskExtensions) {
    if (fs::path p = dir / (stem + ext); IsFile(p)) return p;
  }
  if (fs::path p = dir / (image_file.filename().string() + ".png"); IsFile(p)) return p;
  for (const char* ext : kMaskExtensions) {
    if (fs::path p = dir / (stem + "_mask" + ext); IsFile(p)) return p;
  }
  return {};
}

fs::path DefaultMaskFolder(const fs::path& image_path) {
  const fs::path folder = image_path.parent_path();
  return (folder.has_parent_path() ? folder.parent_path() : fs::path(".")) / "masks";
}

int AttachMaskFolder(Dataset* dataset, const fs::path& dir, bool overwrite) {
  int found = 0;
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec)) return 0;
  for (DatasetFrame& f : dataset->frames) {
    if (!overwrite && !f.mask_path.empty()) continue;
    if (fs::path p = FindMaskFile(dir, f.image_path.filename()); !p.empty()) {
      f.mask_path = p;
      f.mask_marks_background = false;
      ++found;
    }
  }
  return found;
}

int AttachDefaultMaskFolders(Dataset* dataset) {
  int found = 0;
  for (DatasetFrame& f : dataset->frames) {
    if (!f.mask_path.empty() || f.image_path.empty()) continue;
    // The image folder itself is never its own mask folder (masks/x.png beside masks/…).
    const fs::path dir = DefaultMaskFolder(f.image_path);
    if (fs::absolute(dir).lexically_normal() ==
        fs::absolute(f.image_path.parent_path()).lexically_normal()) {
      continue;
    }
    if (fs::path p = FindMaskFile(dir, f.image_path.filename()); !p.empty()) {
      f.mask_path = p;
      ++found;
    }
  }
  return found;
}

Mask LoadMaskFile(const fs::path& path, bool marks_background) {
  const cv::Mat mat = ReadUnchanged(path, "mask");
  cv::Mat colour = mat;
  if (mat.channels() == 4) {
    cv::cvtColor(mat, colour, cv::COLOR_BGRA2BGR);
  }
  cv::Mat one;
  if (colour.channels() == 1) {
    one = colour;
  } else {
    std::vector<cv::Mat> planes;
    cv::split(colour, planes);
    one = planes[0];
    for (size_t c = 1; c < planes.size(); ++c) cv::max(one, planes[c], one);
  }
  // JPEG masks ring around edges: "non-zero" means above a small fraction of the range there.
  const std::string ext = path.extension().string();
  const bool lossy = ext == ".jpg" || ext == ".jpeg" || ext == ".JPG" || ext == ".JPEG";
  // A background mask is the renderer's soft coverage (ROMI's virtual scanner anti-aliases it):
  // inverted, any plant coverage is plant, as a non-zero value of a plant mask is.
  if (marks_background) {
    const double max = one.depth() == CV_32F || one.depth() == CV_64F ? 1.0 : DepthMax(one.depth());
    return Threshold(one, max - (lossy ? 0.25 * max : 1e-6 * max), true);
  }
  return Threshold(one, lossy ? 0.25 * DepthMax(one.depth()) : 0.0, false);
}

std::optional<Mask> MaskFromImageAlpha(const fs::path& image_path) {
  const cv::Mat mat = ReadUnchanged(image_path, "image");
  if (mat.channels() != 4) return std::nullopt;
  cv::Mat alpha;
  cv::extractChannel(mat, alpha, 3);
  double lo = 0, hi = 0;
  cv::minMaxLoc(alpha, &lo, &hi);
  if (lo == hi) return std::nullopt;  // constant alpha says nothing about the plant
  return Threshold(alpha, 0.5 * DepthMax(alpha.depth()), false);
}

void SaveMaskPng(const fs::path& path, const Mask& mask) {
  THROW_CHECK(mask.width > 0 && mask.height > 0 &&
              mask.pixels.size() == static_cast<size_t>(mask.width) * mask.height);
  const cv::Mat mat(mask.height, mask.width, CV_8UC1, const_cast<uint8_t*>(mask.pixels.data()));
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", mat, bytes, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
    throw UserError(path.string(), "cannot encode the mask as PNG");
  }
  WriteFileAtomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace plantnerf

#include "core/frames/frame_source.h"

#include <algorithm>
#include <cctype>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <system_error>

#include "core/util/check.h"

namespace plantnerf::frames {
namespace fs = std::filesystem;

const std::vector<std::string>& ImageFolderExtensions() {
  static const std::vector<std::string> kExtensions = {".png", ".jpg", ".jpeg",
                                                       ".bmp", ".tif", ".tiff"};
  return kExtensions;
}

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool IsImageFile(const fs::path& path) {
  const std::string ext = Lower(path.extension().string());
  const auto& exts = ImageFolderExtensions();
  return std::find(exts.begin(), exts.end(), ext) != exts.end();
}

// Frames from the images of one folder, in file-name order. Every image must have the size of
// the first one (a video has one size, and the selected frames share one camera).
class ImageFolderSource : public FrameSource {
 public:
  ImageFolderSource(fs::path folder, std::vector<fs::path> files)
      : folder_(std::move(folder)), files_(std::move(files)) {}

  bool Next(cv::Mat* bgr) override {
    if (next_ >= files_.size()) return false;
    const fs::path& file = files_[next_];
    cv::Mat image = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (image.empty()) {
      throw UserError(file.string(), "cannot decode image", "",
                      "a readable PNG, JPEG, BMP or TIFF file");
    }
    if (next_ == 0) {
      size_ = image.size();
    } else if (image.size() != size_) {
      throw UserError(file.string(), "image size differs from the first image of the folder",
                      fmt::format("{}x{}", image.cols, image.rows),
                      fmt::format("{}x{} like {}", size_.width, size_.height,
                                  files_.front().filename().string()));
    }
    *bgr = std::move(image);
    ++next_;
    return true;
  }
  int64_t AnnouncedFrameCount() const override { return static_cast<int64_t>(files_.size()); }
  double FramesPerSecond() const override { return 0.0; }
  std::string Describe() const override {
    return fmt::format("image folder {} ({} images)", folder_.string(), files_.size());
  }
  fs::path FramePath(int64_t index) const override {
    if (index < 0 || index >= static_cast<int64_t>(files_.size())) return {};
    return files_[static_cast<size_t>(index)];
  }

 private:
  fs::path folder_;
  std::vector<fs::path> files_;
  size_t next_ = 0;
  cv::Size size_;
};

// Frames of a video file through OpenCV's FFMPEG backend.
class VideoSource : public FrameSource {
 public:
  VideoSource(fs::path path, cv::VideoCapture capture)
      : path_(std::move(path)), capture_(std::move(capture)) {
    announced_ = static_cast<int64_t>(capture_.get(cv::CAP_PROP_FRAME_COUNT));
    if (announced_ < 0) announced_ = 0;
    fps_ = capture_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0.0 && fps_ < 1e4)) fps_ = 0.0;
    width_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
    height_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
  }

  bool Next(cv::Mat* bgr) override {
    cv::Mat frame;
    if (!capture_.read(frame) || frame.empty()) return false;
    if (frame.type() != CV_8UC3) {
      cv::Mat converted;
      if (frame.channels() == 1) {
        cv::Mat merged[] = {frame, frame, frame};
        cv::merge(merged, 3, converted);
      } else {
        frame.convertTo(converted, CV_8UC3);
      }
      frame = converted;
    }
    *bgr = std::move(frame);
    return true;
  }
  int64_t AnnouncedFrameCount() const override { return announced_; }
  double FramesPerSecond() const override { return fps_; }
  std::string Describe() const override {
    return fmt::format("video {} ({}x{}, {:.1f} fps, {} frames announced)", path_.string(), width_,
                       height_, fps_, announced_);
  }

 private:
  fs::path path_;
  cv::VideoCapture capture_;
  int64_t announced_ = 0;
  double fps_ = 0.0;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> OpenFrameSource(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw UserError(path.string(), "no such file or folder", "",
                    "a video file (mp4, avi, mov) or a folder of images");
  }
  if (fs::is_directory(path, ec)) {
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      if (entry.is_regular_file() && IsImageFile(entry.path())) files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) {
      throw UserError(path.string(), "folder holds no images", "",
                      "files ending in .png .jpg .jpeg .bmp .tif or .tiff");
    }
    return std::make_unique<ImageFolderSource>(path, std::move(files));
  }
  if (!fs::is_regular_file(path, ec)) {
    throw UserError(path.string(), "not a regular file or folder", "",
                    "a video file (mp4, avi, mov) or a folder of images");
  }
  const auto size = fs::file_size(path, ec);
  if (!ec && size == 0) {
    throw UserError(path.string(), "the file is empty", "0 bytes", "a video file (mp4, avi, mov)");
  }
  cv::VideoCapture capture;
  const bool opened = capture.open(path.string(), cv::CAP_FFMPEG) && capture.isOpened();
  if (!opened) {
    throw UserError(path.string(), "cannot open as a video (not a video, or corrupt)",
                    fmt::format("{} bytes", ec ? 0 : size),
                    "a video FFMPEG can decode (mp4/H.264, avi, mov) or a folder of images");
  }
  return std::make_unique<VideoSource>(path, std::move(capture));
}

}  // namespace plantnerf::frames

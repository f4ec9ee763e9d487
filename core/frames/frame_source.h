// Sequential frame decoding from a video file (OpenCV's FFMPEG backend: mp4/H.264, avi, mov, ...)
// or from a folder of images (sorted by file name). Frame selection reads every frame once in
// order, so the interface is a forward-only reader; seeking in compressed video is unreliable.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace plantnerf::frames {

// Image file extensions an image folder may hold (lower case, with the dot).
const std::vector<std::string>& ImageFolderExtensions();

// A forward-only reader of the frames of one video or image folder.
class FrameSource {
 public:
  virtual ~FrameSource() = default;

  // Reads the next frame as 8-bit BGR into `bgr`; returns false at the end of the input.
  // Throws UserError when a frame cannot be decoded (an unreadable image, a size change).
  virtual bool Next(cv::Mat* bgr) = 0;
  // Number of frames the container or folder announces; 0 when unknown. Video headers can be
  // wrong (the decoded count is what counts).
  virtual int64_t AnnouncedFrameCount() const = 0;
  // Frames per second from the container; 0 for image folders or when unknown.
  virtual double FramesPerSecond() const = 0;
  // What is being read, e.g. "video cup.mp4 (640x480, 26.8 fps)" or "image folder frames/ (40
  // images)".
  virtual std::string Describe() const = 0;
  // Source file of frame `index` when the input is an image folder (empty for a video).
  virtual std::filesystem::path FramePath(int64_t index) const { return {}; }
};

// Opens `path`: a folder of images (.png .jpg .jpeg .bmp .tif .tiff) or a video file.
// Throws UserError naming the path for a missing path, an empty file, an empty folder, or a file
// that no decoder can open (with the formats that were expected).
std::unique_ptr<FrameSource> OpenFrameSource(const std::filesystem::path& path);

}  // namespace plantnerf::frames

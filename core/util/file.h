// File helpers. Every output file is written atomically: to a temporary file in the same folder,
// flushed, then renamed over the target, so an interrupted run never leaves a half-written file
// and a failed write never destroys the previous version.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace plantnerf {

// Writes `bytes` to `path` atomically (temp + fsync + rename). Creates parent folders.
// Throws UserError naming the path when the folder cannot be written.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view bytes);

// Reads a whole file. Throws UserError("<path>: cannot open ...") when it is missing or unreadable.
std::string ReadFileToString(const std::filesystem::path& path);

// Throws UserError naming `path` and `what` ("transforms.json", "image") unless it is a regular file.
void RequireFile(const std::filesystem::path& path, std::string_view what);
// Throws UserError unless `path` is an existing folder.
void RequireDirectory(const std::filesystem::path& path, std::string_view what);

// An output file written through a temporary path: write to temp_path(), then Commit() renames it
// onto the target. If the object is destroyed without Commit(), the temporary file is removed and
// the target is untouched. For writers (OpenCV, tinygltf, ffmpeg) that want a file name.
class AtomicFile {
 public:
  // Creates the parent folders of `path`. The temporary name keeps the extension of `path`
  // (writers such as cv::imwrite choose the format by extension).
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Where to write the content.
  const std::filesystem::path& temp_path() const { return temp_path_; }
  // The final path.
  const std::filesystem::path& path() const { return path_; }
  // Renames the temporary file onto the target. Throws UserError if the temp file is missing.
  void Commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

}  // namespace plantnerf

#include "core/util/file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/util/check.h"

namespace plantnerf {
namespace fs = std::filesystem;

namespace {

fs::path MakeTempPath(const fs::path& path) {
  static std::atomic<uint64_t> counter{0};
  const std::string name = fmt::format(".{}.tmp{}.{}{}", path.stem().string(), getpid(),
                                       counter++, path.extension().string());
  return path.parent_path() / name;
}

void CreateParent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) {
    throw UserError(parent.string(), "cannot create output folder: " + ec.message());
  }
}

}  // namespace

void WriteFileAtomic(const fs::path& path, std::string_view bytes) {
  CreateParent(path);
  const fs::path tmp = MakeTempPath(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw UserError(path.string(), std::string("cannot write file: ") + std::strerror(errno));
  }
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw UserError(path.string(), "write failed: " + err);
    }
    written += static_cast<size_t>(n);
  }
  ::fsync(fd);
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw UserError(path.string(), "cannot rename temporary file into place: " + err);
  }
}

std::string ReadFileToString(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw UserError(path.string(), "file does not exist");
  if (fs::is_directory(path, ec)) {
    throw UserError(path.string(), "is a folder", "", "a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UserError(path.string(), "cannot open file for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw UserError(path.string(), "read error");
  return ss.str();
}

void RequireFile(const fs::path& path, std::string_view what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw UserError(path.string(), fmt::format("{} not found", what));
  }
  if (!fs::is_regular_file(path, ec)) {
    throw UserError(path.string(), fmt::format("{} is not a regular file", what));
  }
}

void RequireDirectory(const fs::path& path, std::string_view what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw UserError(path.string(), fmt::format("{} not found", what));
  }
  if (!fs::is_directory(path, ec)) {
    throw UserError(path.string(), fmt::format("{} is not a folder", what));
  }
}

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)) {
  CreateParent(path_);
  temp_path_ = MakeTempPath(path_);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_path_, ec);
  }
}

void AtomicFile::Commit() {
  std::error_code ec;
  if (!fs::exists(temp_path_, ec)) {
    throw UserError(path_.string(), "writer produced no output file");
  }
  fs::rename(temp_path_, path_, ec);
  if (ec) throw UserError(path_.string(), "cannot rename temporary file into place: " + ec.message());
  committed_ = true;
}

}  // namespace plantnerf

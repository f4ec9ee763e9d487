#include "core/util/file.h"
#include "core/util/output_paths.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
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

// What kind of thing is at `path` ("a device", "a folder", ...) for messages; "" for a regular file.
std::string KindOf(const struct stat& st) {
  if (S_ISREG(st.st_mode)) return "";
  if (S_ISDIR(st.st_mode)) return "a folder";
  if (S_ISLNK(st.st_mode)) return "a symbolic link";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return "a device";
  if (S_ISFIFO(st.st_mode)) return "a pipe";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  return "not a regular file";
}

// Throws UserError unless `path` is absent or a regular file: a rename would replace a device
// node, a link or a pipe (issue 17: `-o /dev/full` replaced the device as root).
void RequireWritableTarget(const fs::path& path) {
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0) return;  // absent (or unreadable: open/rename will say)
  const std::string kind = KindOf(st);
  if (!kind.empty()) {
    throw UserError(path.string(), "output path is " + kind + "; it is left untouched", "",
                    "a regular file or a new path");
  }
}

void CreateParent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  CreateDirectories(parent, "output folder");
}

// True when `name` is a temporary of MakeTempPath (".<stem>.tmp<PID>.<N><ext>"); sets *pid.
bool ParseTempName(const std::string& name, long* pid) {
  if (name.size() < 7 || name[0] != '.') return false;
  for (size_t at = name.find(".tmp", 1); at != std::string::npos; at = name.find(".tmp", at + 1)) {
    size_t i = at + 4, digits = 0;
    while (i < name.size() && std::isdigit(static_cast<unsigned char>(name[i]))) ++i, ++digits;
    if (digits == 0 || digits > 9 || i >= name.size() || name[i] != '.') continue;
    size_t j = i + 1, counter_digits = 0;
    while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j]))) ++j, ++counter_digits;
    if (counter_digits == 0) continue;
    *pid = std::strtol(name.c_str() + at + 4, nullptr, 10);
    return true;
  }
  return false;
}

// Cleans each folder once per process (a folder of many outputs is not rescanned per write).
void RemoveStaleTemporariesOnce(const fs::path& dir) {
  static std::mutex mutex;
  static std::set<std::string> done;
  const fs::path key = dir.empty() ? fs::path(".") : dir;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!done.insert(key.string()).second) return;
  }
  RemoveStaleTemporaries(key);
}

}  // namespace

bool ProcessIsAlive(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

int RemoveStaleTemporaries(const fs::path& dir) {
  std::error_code ec;
  int removed = 0;
  fs::directory_iterator it(dir, ec);
  if (ec) return 0;
  for (const fs::directory_entry& entry : it) {
    long pid = 0;
    const std::string name = entry.path().filename().string();
    if (!ParseTempName(name, &pid) || pid == static_cast<long>(getpid())) continue;
    if (ProcessIsAlive(pid) || !entry.is_regular_file(ec)) continue;
    if (fs::remove(entry.path(), ec)) ++removed;
  }
  return removed;
}

void CreateDirectories(const fs::path& dir, std::string_view what) {
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return;
  // Name the first part of the path that exists and is not a folder ("-o file.txt/x").
  for (fs::path p = dir; !p.empty() && p != p.root_path(); p = p.parent_path()) {
    struct stat st;
    if (::stat(p.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) {
        throw UserError(dir.string(), fmt::format("cannot create {}: {} is not a folder", what,
                                                  p.string()),
                        "", "a folder or a new path");
      }
      break;
    }
    if (p.parent_path() == p) break;
  }
  fs::create_directories(dir, ec);
  if (ec) throw UserError(dir.string(), fmt::format("cannot create {}: {}", what, ec.message()));
}

void WriteFileAtomic(const fs::path& path, std::string_view bytes) {
  RequireWritableTarget(path);
  CreateParent(path);
  RemoveStaleTemporariesOnce(path.parent_path());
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
  if (::fsync(fd) != 0 && errno != EINVAL) {
    const std::string err = std::strerror(errno);
    ::close(fd);
    ::unlink(tmp.c_str());
    throw UserError(path.string(), "write failed (flushing to disk): " + err);
  }
  if (::close(fd) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw UserError(path.string(), "write failed (closing): " + err);
  }
  try {
    RequireWritableTarget(path);  // again: it may have appeared while writing
  } catch (...) {
    ::unlink(tmp.c_str());
    throw;
  }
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
  RequireWritableTarget(path_);
  CreateParent(path_);
  RemoveStaleTemporariesOnce(path_.parent_path());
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
  RequireWritableTarget(path_);
  fs::rename(temp_path_, path_, ec);
  if (ec) throw UserError(path_.string(), "cannot rename temporary file into place: " + ec.message());
  committed_ = true;
}

}  // namespace plantnerf

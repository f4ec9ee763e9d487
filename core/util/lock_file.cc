#include "core/util/lock_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/output_paths.h"

namespace plantnerf {
namespace fs = std::filesystem;
namespace {

std::string HostName() {
  char name[256] = {};
  if (gethostname(name, sizeof(name) - 1) != 0) return "unknown";
  return name;
}

// Creates the lock file with O_EXCL; false when it exists.
bool TryCreate(const fs::path& path, const std::string& content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return false;
    throw UserError(path.string(), std::string("cannot create the lock file: ") + std::strerror(errno));
  }
  const ssize_t n = ::write(fd, content.data(), content.size());
  ::close(fd);
  if (n != static_cast<ssize_t>(content.size())) {
    ::unlink(path.c_str());
    throw UserError(path.string(), "cannot write the lock file");
  }
  return true;
}

}  // namespace

DirectoryLock::DirectoryLock(const fs::path& dir, const std::string& what) : path_(dir / ".lock") {
  CreateDirectories(dir, what + " folder");
  const std::string host = HostName();
  const std::string content = fmt::format("pid {} host {}\n", getpid(), host);
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (TryCreate(path_, content)) {
      owned_ = true;
      return;
    }
    std::ifstream in(path_);
    std::string pid_word, host_word, owner_host;
    long owner_pid = 0;
    in >> pid_word >> owner_pid >> host_word >> owner_host;
    const bool parsed = pid_word == "pid" && host_word == "host" && owner_pid > 0;
    if (parsed && owner_host != host) {
      throw UserError(dir.string(),
                      fmt::format("the {} is locked by process {} on host {} ({})", what, owner_pid,
                                  owner_host, path_.string()),
                      "", "one run at a time; remove the lock file if that run is gone");
    }
    if (parsed && ProcessIsAlive(owner_pid) && owner_pid != static_cast<long>(getpid())) {
      throw UserError(dir.string(),
                      fmt::format("the {} is in use by another run (process {} on this host, {})",
                                  what, owner_pid, path_.string()),
                      "", "one run at a time: wait for it or stop it");
    }
    // A lock of a dead process (or an unreadable one, e.g. cut short by a kill): clear it.
    std::error_code ec;
    fs::remove(path_, ec);
  }
  throw UserError(path_.string(), "cannot take the lock (it keeps reappearing)");
}

DirectoryLock::~DirectoryLock() {
  if (!owned_) return;
  std::error_code ec;
  fs::remove(path_, ec);
}

}  // namespace plantnerf

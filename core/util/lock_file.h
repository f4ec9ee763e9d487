// A lock on a folder (a project, a batch) so that two runs never write it at once.
#pragma once

#include <filesystem>
#include <string>

namespace plantnerf {

// Holds `<dir>/.lock` while it lives. The file holds the owner's PID and host name
// ("pid 1234 host node7"). Taking the lock:
//  - no lock file: created (O_EXCL), this process owns it;
//  - a lock of this host whose PID is no longer alive (a killed run): taken over;
//  - otherwise: UserError naming the folder, the owner's PID and host, and what to do.
// The destructor removes the file. A lock left by a killed process is cleared by the next run.
class DirectoryLock {
 public:
  // Creates `dir` when needed (CreateDirectories). `what` names the folder ("project").
  DirectoryLock(const std::filesystem::path& dir, const std::string& what);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

  // The lock file.
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  bool owned_ = false;
};

}  // namespace plantnerf

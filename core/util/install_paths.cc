#include "core/util/install_paths.h"

#include <cstdlib>
#include <system_error>

namespace plantnerf {
namespace fs = std::filesystem;

fs::path ExecutablePath() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p;
}

fs::path ResourceDirectory(const fs::path& source_tree_dir) {
  if (const char* env = std::getenv("PLANTNERF_RESOURCE_DIR"); env && *env) return fs::path(env);
  std::error_code ec;
  const fs::path exe = ExecutablePath();
  if (!exe.empty()) {
    const fs::path installed = (exe.parent_path() / ".." / "share" / "plantnerf").lexically_normal();
    if (fs::is_directory(installed / "presets", ec)) return installed;
  }
  return source_tree_dir;
}

}  // namespace plantnerf

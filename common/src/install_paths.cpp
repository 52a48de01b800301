#include "retarget/common/install_paths.hpp"

#include <unistd.h>

#include <filesystem>
#include <system_error>

namespace retarget::config {
namespace fs = std::filesystem;

std::string ExecutableDir() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (error || self.empty()) return {};
  return self.parent_path().string();
}

std::string ShareDir() {
  const std::string exe_dir = ExecutableDir();
  if (exe_dir.empty()) return {};
  fs::path dir(exe_dir);
  for (int up = 0; up <= 3 && !dir.empty(); ++up) {
    std::error_code error;
    const fs::path candidate = dir / "share" / "retarget";
    if (fs::is_directory(candidate, error)) return candidate.lexically_normal().string();
    if (dir == dir.root_path()) break;
    dir = dir.parent_path();
  }
  return {};
}

std::string ShareFile(const std::string& relative) {
  const std::string share = ShareDir();
  if (!share.empty()) {
    // Links resolved (the build tree's share/retarget/config is a link to the source tree's
    // config/), so every program names the same file the same way.
    const fs::path found = fs::path(share) / relative;
    std::error_code error;
    const fs::path canonical = fs::canonical(found, error);
    return error ? found.string() : canonical.string();
  }
  const std::string exe_dir = ExecutableDir();
  return ((exe_dir.empty() ? fs::path(".") : fs::path(exe_dir)) / ".." / "share" / "retarget" / relative)
      .lexically_normal()
      .string();
}

std::string DefaultConfigDir() { return ShareFile("config"); }

std::string FindProgramNearSelf(const std::vector<std::string>& relative_candidates) {
  const std::string exe_dir = ExecutableDir();
  if (exe_dir.empty()) return {};
  for (const std::string& relative : relative_candidates) {
    const fs::path candidate = (fs::path(exe_dir) / relative).lexically_normal();
    std::error_code error;
    if (fs::is_regular_file(candidate, error) && access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return {};
}

}  // namespace retarget::config

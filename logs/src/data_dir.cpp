// Run-time lookup of pivot's data folder (data_dir.hpp).
#include "pivot/logs/data_dir.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace pivot::logs {

std::string installed_data_dir() {
  if (const char* env = std::getenv("PIVOT_DATA_DIR"); env != nullptr && *env != '\0') return env;
  // /proc/self/exe names the executable itself, wherever it was started from and through links.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const std::filesystem::path share =
      (exe.parent_path() / ".." / "share" / "pivot").lexically_normal();
  return std::filesystem::is_directory(share, ec) ? share.string() : std::string();
}

std::string data_dir(std::string_view part, std::string_view build_tree_dir) {
  const std::string installed = installed_data_dir();
  if (installed.empty()) return std::string(build_tree_dir);
  return (std::filesystem::path(installed) / part).string();
}

}  // namespace pivot::logs

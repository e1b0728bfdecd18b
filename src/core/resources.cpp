#include "core/resources.hpp"

#include <cstdlib>
#include <system_error>

#include "core/error.hpp"

namespace motionlab {

namespace fs = std::filesystem;

namespace {

// A folder counts as the resource folder when it holds the experiment profiles.
bool holds_resources(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "experiments/profiles", ec);
}

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

std::vector<fs::path> resource_candidates() {
  std::vector<fs::path> out;
  if (const char* env = std::getenv("MOTIONLAB_DATA_DIR"); env && *env) {
    out.emplace_back(env);
    return out;  // an explicit choice is the only one
  }
  const fs::path dir = executable_dir();
  if (!dir.empty()) {
    out.push_back((dir / MOTIONLAB_RESOURCE_REL).lexically_normal());
    out.push_back(dir / "share/motionlab");
  }
  return out;
}

fs::path resource_dir() {
  const auto candidates = resource_candidates();
  for (const auto& c : candidates)
    if (holds_resources(c)) return c;
  if (const char* env = std::getenv("MOTIONLAB_DATA_DIR"); env && *env)
    throw InputError(std::string("MOTIONLAB_DATA_DIR=") + env + ": no experiments/profiles/ there (point it at "
                     "<prefix>/share/motionlab or at a motionlab checkout)");
  std::string looked;
  for (const auto& c : candidates) looked += (looked.empty() ? "" : ", ") + c.string();
  throw InputError("motionlab's resources (experiments/, sweeps/) are not installed beside the executable (looked in " +
                   (looked.empty() ? std::string("nothing: /proc/self/exe is unreadable") : looked) +
                   "); reinstall, or set MOTIONLAB_DATA_DIR to a folder that holds them");
}

fs::path resource_path(const std::string& rel) {
  const fs::path dir = resource_dir();
  const fs::path p = dir / rel;
  std::error_code ec;
  if (!fs::exists(p, ec)) throw InputError(p.string() + ": not found in motionlab's resources (" + dir.string() + ")");
  return p;
}

}  // namespace motionlab

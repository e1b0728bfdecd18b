// Where a result came from: motionlab version and git state, LibTorch, compiler, host.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace motionlab {

struct Provenance {
  std::string version, git_sha, libtorch, compiler, host;
  bool git_dirty = false;
  nlohmann::json to_json() const;
};

Provenance provenance();
std::string version_line();  // "motionlab 0.1.0 (git abc123, dirty) LibTorch 1.13.0"

}  // namespace motionlab

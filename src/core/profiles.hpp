// Size profiles: `paper` (the paper's nuScenes settings, for GPUs), `cpu` (the synthetic default scaled to
// 2 CPU cores) and `tiny` (seconds per job, for tests).
#pragma once

#include <string>

#include "core/registry.hpp"

namespace motionlab {

struct Profile {
  std::string name;
};

const Registry<Profile>& profiles();

}  // namespace motionlab

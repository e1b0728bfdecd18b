// Size profiles: `paper` (the paper's nuScenes settings, for GPUs), `cpu` (the synthetic default scaled to
// 2 CPU cores) and `tiny` (seconds per job, for tests).
#pragma once

#include <string>

#include "core/registry.hpp"

namespace motionlab {

struct Profile {
  std::string name;
  int grid = 256;        // BEV cells per side (the x and y ranges are +-grid * 0.125 m at 0.25 m cells)
  int height_bins = 13;  // z bins over (-3, 2) at 0.4 m
  double width = 1.0;    // network width multiplier
};

const Registry<Profile>& profiles();

}  // namespace motionlab

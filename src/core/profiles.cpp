#include "core/profiles.hpp"

namespace motionlab {

const Registry<Profile>& profiles() {
  static const Registry<Profile>* reg = [] {
    auto* r = new Registry<Profile>("profile");
    r->add("paper", "nuScenes settings of the paper: 256x256x13 grid, 5 frames, full epochs (GPU)", {"paper", 256, 13, 1.0});
    r->add("cpu", "synthetic default sized for 2 CPU cores: one job in <= 10 min", {"cpu", 128, 13, 0.5});
    r->add("tiny", "seconds per job: tests and smoke runs", {"tiny", 64, 13, 0.25});
    r->add("waymo", "Waymo settings of the paper: v1 segments at 10 Hz, 256x256x13 grid over [-1, 4] m (GPU)", {"waymo", 256, 13, 1.0});
    r->add("waymo_cpu", "the cpu profile on a synthetic Waymo-format world (v1 segments at 10 Hz): the Waymo table on 2 cores", {"waymo_cpu", 128, 13, 0.5});
    r->add("waymo_tiny", "the tiny profile on a synthetic Waymo-format world: tests and smoke runs", {"waymo_tiny", 64, 13, 0.25});
    register_listing("profile", [r] { return r->listing(); });
    return r;
  }();
  return *reg;
}

}  // namespace motionlab

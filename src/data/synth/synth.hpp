// `motionlab data synth`: generates a synthetic driving dataset in the nuScenes v1.0 layout (tables,
// samples/ and sweeps/ point files, lidarseg labels, a split file), deterministically from a seed, with
// scenes simulated in parallel and the whole folder written under a temporary name and renamed at the end.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/registry.hpp"
#include "data/synth/lidar.hpp"
#include "data/synth/world.hpp"

namespace motionlab::data::synth {

struct SynthProfile {
  std::string name;
  int scenes = 8;
  // Scenes of the val and test splits (the rest train; scenes are assigned train, val, test in index
  // order). 0: 10 % and 25 % of the scenes; also where --scenes changes the count.
  int val_scenes = 0, test_scenes = 0;
  double duration_s = 8.0;  // per scene; keyframes every 0.5 s, sweeps at 20 Hz
  LidarSpec lidar;
  SceneOptions scene;
  std::string doc;
};
const Registry<SynthProfile>& synth_profiles();

struct SynthOptions {
  std::filesystem::path out;
  std::string profile = "cpu";
  int scenes = 0;  // 0: the profile's
  std::uint64_t seed = 0;
  bool overwrite = false;
  int threads = 0;
  std::string version = "v1.0-synth";
  std::string format = "nuscenes";  // nuscenes (v1.0 tables and .pcd.bin files) or waymo (v1 segments)
  bool progress = true;
};

// A generator's output folder, staged under a temporary name beside it (".<name>.tmp-<pid>"): the checks
// (a folder name; an existing non-empty folder only with overwrite), the partial folders of killed runs
// removed, the temporary folder removed unless commit() swapped it into place.
class StagedFolder {
 public:
  StagedFolder(const std::filesystem::path& out, bool overwrite);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  const std::filesystem::path& path() const { return tmp_; }
  const std::filesystem::path& target() const { return out_; }
  void commit();

 private:
  std::filesystem::path out_, tmp_;
  bool committed_ = false;
};

// The number of scenes to generate (--scenes or the profile's); InputError outside 3..5000.
int scene_count(const SynthOptions& options, const SynthProfile& profile);

// Scenes per split: the profile's fixed counts at its own scene count, else 10 % val and 25 % test; the
// scenes are assigned train, val, test in index order.
struct SplitCounts {
  int train = 0, val = 0, test = 0;
};
SplitCounts split_counts(const SynthProfile& profile, int scenes);

struct SynthSummary {
  int scenes = 0, sweeps = 0, keyframes = 0, annotations = 0;
  std::uint64_t points = 0, bytes = 0;
  double seconds = 0;
  std::vector<std::string> split_train, split_val, split_test;  // scene names
};

// InputError (nothing written) for an unknown profile, an absurd size, or an existing non-empty output
// folder without `overwrite`.
SynthSummary generate_dataset(const SynthOptions& options);

// Scene seed and split of scene i (shared with the tests, which rebuild a scene's world).
std::uint64_t scene_seed(std::uint64_t seed, int scene);
std::uint64_t sweep_seed(std::uint64_t seed, int scene, int sweep);  // the LiDAR noise of one sweep
// The LIDAR_TOP mounting: sensor -> ego (x right, y forward, z up; 1.84 m above the ground).
SensorPose lidar_mount();
SensorPose sensor_pose(const EgoPose& ego);

}  // namespace motionlab::data::synth

// `motionlab data synth --format waymo`: the synthetic world seen by a Waymo-like 64-beam TOP lidar at
// 10 Hz, written as Waymo Open Dataset v1 segments (TFRecord of Frame messages with real zlib range
// images, per-pixel vehicle poses, calibrations and laser labels with speeds and stable ids).
#pragma once

#include <Eigen/Dense>

#include "data/synth/lidar.hpp"
#include "data/synth/synth.hpp"
#include "data/waymo/frame.hpp"

namespace motionlab::data::synth {

struct WaymoLidarSpec {
  int beams = 64;
  int columns = 1000;  // the real TOP has 2650
  // The real TOP's spread (the mmdet3d fixture: -0.3073 to 0.0409 rad), denser towards the horizon.
  double inclination_min = -0.3073, inclination_max = 0.0409;
  double max_range = 75.0;
  // lidar -> vehicle: the real TOP's mounting (x 1.43 m, z 2.184 m) and extrinsic yaw (2.5914 rad).
  double x = 1.43, y = 0.0, z = 2.184, yaw = 2.5914;
  // The beam inclinations, ascending (what the calibration lists).
  std::vector<double> inclinations() const;
  Eigen::Matrix4d extrinsic() const;
  // The TOP's pose in the global frame for an ego pose, and the ray caster's settings (noise and dropout
  // of `profile`, this lidar's columns and range, no ego roof).
  SensorPose sensor(const EgoPose& ego) const;
  LidarSpec caster_spec(const LidarSpec& profile) const;
};

// The Waymo layout: <out>/training/*.tfrecord (train and val scenes), <out>/validation/*.tfrecord (test
// scenes, as the paper tests on WOD validation), splits.txt naming each segment's split, synth.json.
// Same checks, atomic folder swap and determinism as the nuScenes form.
SynthSummary generate_waymo_dataset(const SynthOptions& options);

// Frame `i` of scene `scene`: the Frame message with its TOP range image, computed from the world; adds
// its valid pixels to `points`.
waymo::Frame waymo_frame(const World& world, const SynthOptions& options, const SynthProfile& profile, int scene, int i,
                         const WaymoLidarSpec& lidar, std::uint64_t* points = nullptr);

// The context name of a scene ("<seed>_<scene, from 0001>_synth") and its segment file's stem
// ("segment-<context>_with_camera_labels", as the real files are named).
std::string waymo_context_name(std::uint64_t seed, int scene);
std::string waymo_segment_name(std::uint64_t seed, int scene);

}  // namespace motionlab::data::synth

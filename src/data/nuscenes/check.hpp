// `motionlab data check`: validates a nuScenes-format dataroot (real or synthetic) and summarises it:
// tables and links, sweep chains, point and lidarseg files, plus per-keyframe statistics (points, ground /
// static structure / foreground fractions) and instances by class and speed group.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace motionlab::data::nuscenes {

struct CheckOptions {
  std::filesystem::path root;
  std::string version;  // empty: the one folder under root that holds scene.json
  int threads = 0;
  bool progress = true;
  // Keyframes (evenly spaced) that the paper's RANSAC labels for the ground-share statistic; 0 = none.
  int ground_keyframes = 400;
};

// The share of a keyframe's points that the paper's RANSAC (default GroundOptions) calls ground, on the two
// real nuScenes LIDAR_TOP keyframes in tests/data/real/mmdet3d-nuscenes-demo (n008 ...603597909 and n015
// ...927647951; test CheckGround.RealRangesAreTheRansacSharesOfTheRealSweeps recomputes them), counted over
// all points, over the points left by close-point removal (|x| < 1 and |y| < 1: the ego roof and the
// no-return points; what the methods see), and over those inside the fit box (+-32 m, z in (-3, 2)).
struct RealRange {
  const char* what;
  double lo, hi;
};
constexpr RealRange kRealGroundShare[3] = {{"all points", 0.417, 0.486},
                                           {"after close removal", 0.638, 0.708},
                                           {"after close removal, in +-32 m", 0.758, 0.767}};

// One sweep's point and ground counts, the three ways of kRealGroundShare, by the paper's RANSAC.
struct GroundShareCounts {
  std::size_t points[3] = {0, 0, 0}, ground[3] = {0, 0, 0};
  double share(int v) const { return points[v] ? double(ground[v]) / double(points[v]) : 0.0; }
};
GroundShareCounts ground_share_counts(const float* xyz, std::size_t n);

struct GroundShare {
  double mean = 0, p10 = 0, p90 = 0;  // over keyframes
};

struct CheckReport {
  std::string version;
  std::vector<std::string> problems;  // the first few, each naming the file or row
  std::size_t problem_count = 0;
  std::string summary;                // human-readable tables
  // Figures (also in the summary) for tests and notes.
  double points_per_keyframe = 0, ground_fraction = 0, structure_fraction = 0, foreground_fraction = 0;
  // The paper's RANSAC over ground_keyframes keyframes: mean share of ground points, its 10th and 90th
  // percentiles over keyframes (three ways, as kRealGroundShare), and the mean count of non-ground points
  // after close removal (what NG methods learn from).
  std::size_t ransac_keyframes = 0;
  GroundShare ransac_share[3];  // in kRealGroundShare's order
  double ransac_nonground_points = 0;
  std::size_t keyframes = 0, sweeps = 0, annotations = 0;
  bool ok() const { return problem_count == 0; }
};

CheckReport check_dataset(const CheckOptions& options);

// The version folder under root (the one holding scene.json); InputError if none or several.
std::string detect_version(const std::filesystem::path& root);

}  // namespace motionlab::data::nuscenes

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
};

struct CheckReport {
  std::string version;
  std::vector<std::string> problems;  // the first few, each naming the file or row
  std::size_t problem_count = 0;
  std::string summary;                // human-readable tables
  // Figures (also in the summary) for tests and notes.
  double points_per_keyframe = 0, ground_fraction = 0, structure_fraction = 0, foreground_fraction = 0;
  std::size_t keyframes = 0, sweeps = 0, annotations = 0;
  bool ok() const { return problem_count == 0; }
};

CheckReport check_dataset(const CheckOptions& options);

// The version folder under root (the one holding scene.json); InputError if none or several.
std::string detect_version(const std::filesystem::path& root);

}  // namespace motionlab::data::nuscenes

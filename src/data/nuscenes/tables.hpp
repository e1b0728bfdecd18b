// Reader of a nuScenes v1.0 dataroot's JSON tables (real v1.0-mini / trainval, Lyft-style v1.01, and the
// synthetic v1.0-synth): the tables motion prediction needs, token indices, LIDAR_TOP sample_data chains.
// sample_data keeps only LIDAR_TOP rows, so memory stays far below the size of the trainval table.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

namespace motionlab::data::nuscenes {

using Quat = std::array<double, 4>;  // Hamilton, stored (w, x, y, z)
using Vec3 = std::array<double, 3>;

struct Scene {
  std::string token, name, first_sample_token, last_sample_token;
  int nbr_samples = 0;
};
struct Sample {
  std::string token, scene_token, prev, next;
  std::int64_t timestamp = 0;
  int lidar = -1;                 // index into sample_data of its LIDAR_TOP keyframe
  std::vector<int> annotations;   // indices into annotations, in file order
};
struct SampleData {
  std::string token, sample_token, ego_pose_token, calibrated_sensor_token, filename, prev, next;
  std::int64_t timestamp = 0;     // microseconds
  bool is_key_frame = false;
  int ego_pose = -1, calibrated_sensor = -1, prev_index = -1, next_index = -1, sample = -1;
};
struct Pose {
  std::string token;
  Vec3 translation{};
  Quat rotation{1, 0, 0, 0};
};
struct Annotation {
  std::string token, sample_token, instance_token, prev, next;
  Vec3 translation{}, size{};  // size = (w, l, h)
  Quat rotation{1, 0, 0, 0};
  int instance = -1;
};
struct Instance {
  std::string token, category_token;
  int category = -1;
};
struct Category {
  std::string token, name;
  int index = -1;  // lidarseg class index, -1 when the release has none
};

struct Tables {
  std::filesystem::path root;
  std::string version;
  std::vector<Scene> scenes;
  std::vector<Sample> samples;
  std::vector<SampleData> lidar;  // LIDAR_TOP sample_data only
  std::vector<Pose> ego_poses, calibrations;
  std::vector<Annotation> annotations;
  std::vector<Instance> instances;
  std::vector<Category> categories;
  std::unordered_map<std::string, std::string> lidarseg;  // sample_data token -> lidarseg file (relative)
  std::unordered_map<std::string, int> sample_index, lidar_index, instance_index;
  // prev/next links to rows the tables do not hold (subsets such as the fixtures): treated as the end of
  // the chain, counted and logged. Links that must resolve (poses, calibrations, samples, instances,
  // categories) are errors instead.
  int dangling_links = 0;

  const std::string& category_name(const Annotation& a) const;
};

// Loads <root>/<version>/*.json. InputError naming the file (and the row and field) for a missing table or
// column, a wrong type, a duplicate token or a dangling link.
Tables load_tables(const std::filesystem::path& root, const std::string& version);

}  // namespace motionlab::data::nuscenes

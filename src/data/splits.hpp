// Split files: "train: 0 1 2 ..." lines of scene indices (positions in scene.json), '#' comments. The
// synthetic generator writes one beside its tables; real nuScenes uses MotionNet's (data/splits/).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace motionlab::data {

struct Splits {
  std::filesystem::path source;
  std::map<std::string, std::vector<int>> scenes;  // split name -> scene indices, in file order
  const std::vector<int>& get(const std::string& split) const;  // InputError naming the file
};

// InputError naming the file and line for malformed content (a non-integer, a negative index, a scene in
// two splits, an empty split list).
Splits read_splits(const std::filesystem::path& path);

// The split file for a dataroot: <root>/splits.txt when present, otherwise MotionNet's nuScenes split
// (data/splits/nuscenes_motionnet.txt in the source tree) for v1.0-trainval; InputError otherwise.
std::filesystem::path splits_file_for(const std::filesystem::path& root, const std::string& version);

}  // namespace motionlab::data

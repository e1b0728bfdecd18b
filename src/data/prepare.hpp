// Sample preparation (`motionlab data prepare`): MotionNet's sweep selection per split (30/25 back and 20
// forward sweeps, keyframe step 1 / 2 with its parity rule), synchronisation into the keyframe's LIDAR_TOP
// frame, sparse BEV voxels of the 5 input frames, GT motion from boxes, and the -0.5 / 0 / +0.5 s keyframe
// clouds with FG/BG labels, annotation ranks (every ratio) and RANSAC ground masks, one cache file each.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "config/experiment.hpp"
#include "data/bev_grid.hpp"
#include "data/cache.hpp"
#include "data/gt.hpp"
#include "data/nuscenes/tables.hpp"
#include "data/sample_record.hpp"
#include "data/splits.hpp"
#include "geometry/ransac.hpp"

namespace motionlab::data {

BevGrid grid_of(const config::DataConfig& d);

// MotionNet's per-split sweep selection (spec section 1).
struct SplitRule {
  int back = 30, forward = 20, keyframe_step = 1;
  // Train: MotionNet builds a pair per keyframe (r and the next sweep) before it saves either, so a keyframe
  // is kept only when the next sweep also has its `forward` future sweeps (forward + 1 after r).
  bool pair_with_next = false;
  static SplitRule of(const std::string& split);  // train: 30/20/1 paired, val and test: 25/20/2
};

// One sample of a cache: its name ("<sceneIdx>_<k>"), split, scene (or segment) index and position in it.
struct SampleJob {
  std::string name;
  std::string split;
  int scene = 0, k = 0;
};

struct SampleSpec : SampleJob {
  int sample = -1;                 // keyframe sample index in the tables
  std::vector<int> back, forward;  // sample_data indices: back[0] = r, back[j] = j sweeps earlier; forward[s] = s + 1 later
};

std::vector<SampleSpec> select_samples(const nuscenes::Tables& t, const Splits& splits, const std::string& split);

// The hash that identifies a cache: the data config fields that change its content, the ground options,
// the cache format version and a fingerprint of the dataset's tables.
std::string data_config_hash(const config::DataConfig& d, const std::filesystem::path& root, const std::string& version);
// The data.ground part of that hash (from the options' schema).
nlohmann::json ground_cache_json(const geometry::GroundOptions& g);

// The RANSAC seed of a keyframe's ground mask, from its token (the same mask at every rebuild).
std::uint64_t ground_seed(const std::string& token);

// A GT result over `steps` future sweeps, moved into the record.
void store_gt(SampleRecord& rec, GtResult&& gt, int steps);

// One input frame's occupied voxels (i, j, k), appended to the record with their count.
void append_frame_voxels(SampleRecord& rec, const std::vector<float>& kept, const BevGrid& grid);

// Sweep `sweep` in the frame of sweep `reference`, MotionNet's way: the float64 chain, float32 points,
// close points removed after the transform, then the strict crop. raw_index: file position of each point.
std::vector<float> synced_points(const nuscenes::Tables& t, int sweep, int reference, const BevGrid& grid,
                                 std::vector<std::uint32_t>* raw_index);

// The GT inputs of a sample: its boxes at r and at each future sweep (interpolated between keyframes), in
// frame r, for the reference sweep's kept points `current` (N x 3).
GtInput gt_input_for(const nuscenes::Tables& t, const SampleSpec& spec, const std::vector<float>& current,
                     int future_sweeps);

// Builds one sample's arrays. InputError naming the file for unreadable point or label files.
CacheWriter build_sample(const nuscenes::Tables& t, const SampleSpec& spec, const config::DataConfig& d,
                         nlohmann::json* meta);

struct PrepareOptions {
  std::filesystem::path dataset, out;
  std::string version;
  config::DataConfig data;
  std::vector<std::string> splits{"train", "val", "test"};
  int threads = 0;
  bool progress = true;
};

struct PrepareSummary {
  std::size_t samples = 0, built = 0, reused = 0;
  std::size_t overlap_kept = 0;  // GtResult::overlap_kept summed over the samples built
  std::map<std::string, std::size_t> per_split;
  double seconds = 0;
  std::string hash;
};

// The driver of every dataset format: checks the folder against the manifest, writes the manifest
// ("building", then "complete"), keeps the valid entries of this hash and builds the others with
// `build(job, meta)` in parallel, stoppable between samples.
using BuildSample = std::function<CacheWriter(const SampleJob& job, nlohmann::json* meta)>;
PrepareSummary run_prepare(const PrepareOptions& options, const std::string& hash,
                           const std::map<std::string, std::vector<SampleJob>>& jobs, const BuildSample& build);

// Incremental: valid entries of this config are kept, others rebuilt; a cache folder of another data
// config is refused (InputError naming both hashes). The manifest is written at the start ("building")
// and at the end ("complete"), each sample file atomically.
PrepareSummary prepare_cache(const PrepareOptions& options);

// True when root holds a complete cache of the data config with this hash (what open_cache accepts).
bool cache_ready(const std::filesystem::path& root, const std::string& hash);

// The default cache folder of a data config: <cache_dir>/<dataset folder name>-<hash prefix>.
std::filesystem::path default_cache_dir(const std::filesystem::path& cache_dir, const config::DataConfig& d);

struct CacheEntry {
  std::string name, split;
  int scene = 0, k = 0;
  std::filesystem::path file;
};

struct CacheIndex {
  std::filesystem::path root;
  std::string hash;
  nlohmann::json data_config;
  std::map<std::string, std::vector<CacheEntry>> splits;
  const std::vector<CacheEntry>& split(const std::string& name) const;  // InputError when absent or empty
};

// Opens a complete cache; InputError (naming the folder and what to run) when it is missing, incomplete,
// or built with another data config.
CacheIndex open_cache(const std::filesystem::path& root, const std::string& expected_hash);

}  // namespace motionlab::data

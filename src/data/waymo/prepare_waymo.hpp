// `motionlab data prepare` of a Waymo v1 folder (data.format: waymo): the public WeakMotion pipeline's
// Waymo samples (spec: Waymo §4-5). Samples at frames 10, 20, ... (10 <= i <= N - 11) of each segment; the
// input frames i - (T-1) s, ..., i (T = data.num_frames, s = data.frame_stride; the waymo profile: 5
// frames 0.2 s apart) synchronised into frame i's vehicle frame in float64, close points (|x|, |y| < 1 m
// around the vehicle origin) removed, then the strict crop; motion GT from each frame's own labels matched
// by id over data.future_sweeps frames (sign boxes and vanished ids move by zero and stay valid); the weak
// frames i - 5, i, i + 5 (+-0.5 s) labelled FG / BG by their own boxes (signs are BG), with annotation
// ranks counted against min(N, 50000) points and RANSAC ground masks.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "data/prepare.hpp"
#include "data/waymo/frame.hpp"

namespace motionlab::data::waymo {

// The segment files of a Waymo folder: training/*.tfrecord then validation/*.tfrecord, each sorted by
// name (also *.tfrecord directly under the folder, first). InputError naming the folder when it has none.
std::vector<std::filesystem::path> segment_files(const std::filesystem::path& root);

// The splits of a Waymo folder: <root>/splits.txt (indices into segment_files) when present; otherwise
// training/ is train and validation/ test (the paper's protocol), and there is no val split.
Splits waymo_splits(const std::filesystem::path& root);

// What identifies the dataset in the cache key: the segments' relative paths and sizes, splits.txt and
// synth.json (no segments for a folder that does not exist).
nlohmann::json waymo_fingerprint(const std::filesystem::path& root);

PrepareSummary prepare_waymo_cache(const PrepareOptions& options);

// Frame i's points (first return of every lidar, outside no-label zones) in its own vehicle frame.
std::vector<float> frame_xyz(const Frame& frame, const std::string& where);

// The Waymo frames of the samples (i = 10, 20, ... with 10 <= i <= frames - 11).
std::vector<int> sample_frames(int frames);

}  // namespace motionlab::data::waymo

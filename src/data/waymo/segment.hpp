// A Waymo v1 segment file read frame by frame, and a one-screen summary of it (`motionlab data waymo`).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "data/waymo/frame.hpp"
#include "data/waymo/range_image.hpp"

namespace motionlab::data::waymo {

// Calls `visit(frame, where)` for each frame of a segment in file order ("FILE: record N"); the errors of
// the framing and the parser as theirs. Returns the number of frames.
std::size_t for_each_frame(const std::filesystem::path& file,
                           const std::function<void(const Frame&, const std::string& where)>& visit);

// Lines describing a segment: its context, and per frame the time, pose, lidars and labels by type; with
// `decode_points`, the points of each lidar (first return) and how many are in no-label zones.
std::string describe_segment(const std::filesystem::path& file, bool decode_points);

// `data check` of a Waymo folder: every segment read whole (both CRCs of every record, every Frame parsed,
// every range image decoded), each problem a line naming the file, record and field (the first 20 kept,
// all counted), and a summary: segments per folder, frames, points per frame by lidar, labels by type, the
// samples the pipeline would take.
struct WaymoCheck {
  std::vector<std::string> problems;
  std::size_t problem_count = 0;
  std::string summary;
  std::size_t segments = 0, frames = 0, samples = 0;
  bool ok() const { return problem_count == 0; }
};
WaymoCheck check_waymo_folder(const std::filesystem::path& root, int threads);

}  // namespace motionlab::data::waymo

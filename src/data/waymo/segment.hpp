// A Waymo v1 segment file read frame by frame, and a one-screen summary of it (`motionlab data waymo`).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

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

}  // namespace motionlab::data::waymo

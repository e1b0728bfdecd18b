// Waymo v1 range images to points (spec: Waymo §3): zlib-inflated MatrixFloat images, per-row beam
// inclinations (the calibration's, or uniform), per-column azimuths, the lidar extrinsic, and for TOP the
// per-pixel vehicle pose (rolling-shutter correction) back into the frame's vehicle frame. Computed in
// float32 as the public pipeline computes it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "data/waymo/frame.hpp"

namespace motionlab::data::waymo {

// A MatrixFloat: dims outermost first, data row-major.
struct MatrixFloat {
  std::vector<std::int32_t> dims;
  std::vector<float> data;
};

// zlib (RFC 1950). inflate: InputError "<where>: <what>" for data that does not inflate or inflates past
// `max_bytes` (a bomb).
std::string zlib_inflate(std::string_view compressed, const std::string& where,
                         std::size_t max_bytes = std::size_t(512) << 20);
std::string zlib_deflate(std::string_view bytes, int level = 6);

// Parses a serialized MatrixFloat; InputError when the product of dims is not the data's size.
MatrixFloat parse_matrix_float(std::string_view bytes, const std::string& where);
std::string serialize_matrix_float(const MatrixFloat& m);

struct RangeImageOptions {
  bool second_return = false;  // the public WeakMotion pipeline uses the first return only
  // The most bytes one image may inflate to (a real TOP range image is 2.7 MB, its pose image 4 MB).
  std::size_t max_image_bytes = std::size_t(64) << 20;
};

// The points of one frame in its vehicle frame, lidars in LaserName order (TOP, FRONT, SIDE_LEFT,
// SIDE_RIGHT, REAR), valid pixels (range > 0) row-major within each, first return then (optionally) second.
struct WaymoPoints {
  std::vector<float> xyz;         // 3 per point
  std::vector<float> intensity;   // 1 per point
  std::vector<float> elongation;  // 1 per point
  std::vector<float> nlz;         // 1 per point: 1 inside a no-label zone, -1 outside
  std::vector<std::uint8_t> laser;  // LaserName per point
  std::size_t size() const { return intensity.size(); }
};

// InputError naming `where`, the lidar and the field for: a range image whose shape is not [H, W, 4], a
// pose image that is not [H, W, 6] of the same H and W, a TOP image without a pose image, a lidar without
// a calibration or extrinsic, beam inclinations whose count is not H, a frame without a pose.
WaymoPoints frame_points(const Frame& frame, const std::string& where, const RangeImageOptions& options = {});

// The inclination of each row (row 0 the highest beam): the calibration's beam_inclinations if given,
// else uniform between min and max; reversed (spec: Waymo §3.3).
std::vector<float> row_inclinations(const LaserCalibration& calibration, int height);

}  // namespace motionlab::data::waymo

// The parts of a Waymo Open Dataset v1 `Frame` that motionlab uses (spec: Waymo §2): the context with its
// lidar calibrations, the timestamp, the vehicle pose, the range images of each lidar and the laser labels.
// Parsed from one TFRecord record by a wire-format walker; unknown fields (cameras, images, map) skipped.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace motionlab::data::waymo {

using Matrix4d = std::array<double, 16>;  // row-major 4x4

enum LaserName : int { kUnknownLaser = 0, kTop = 1, kFront = 2, kSideLeft = 3, kSideRight = 4, kRear = 5 };
// "TOP", "FRONT", ... ("laser N" for another value).
std::string laser_name(int name);

// Label.Type: 0 UNKNOWN, 1 VEHICLE, 2 PEDESTRIAN, 3 SIGN, 4 CYCLIST.
enum LabelType : int { kTypeUnknown = 0, kVehicle = 1, kPedestrian = 2, kSign = 3, kCyclist = 4 };

struct LaserCalibration {
  int name = 0;
  std::vector<double> beam_inclinations;  // rad; empty: uniform between min and max
  double beam_inclination_min = 0, beam_inclination_max = 0;
  Matrix4d extrinsic{};  // lidar -> vehicle
  bool has_extrinsic = false;
};

struct RangeImage {
  std::string range_image_compressed;       // zlib of a MatrixFloat [H, W, 4]
  std::string range_image_pose_compressed;  // zlib of a MatrixFloat [H, W, 6]; TOP return 1 only
  bool empty() const { return range_image_compressed.empty(); }
};

struct Laser {
  int name = 0;
  RangeImage ri_return1, ri_return2;
};

struct Box {  // vehicle frame; width is the y extent, length the x extent
  double center_x = 0, center_y = 0, center_z = 0, width = 0, length = 0, height = 0, heading = 0;
};

struct Metadata {
  double speed_x = 0, speed_y = 0, speed_z = 0, accel_x = 0, accel_y = 0, accel_z = 0;
};

struct Label {
  Box box;
  Metadata metadata;
  int type = 0;
  std::string id;
  int num_lidar_points_in_box = 0;
  int num_top_lidar_points_in_box = 0;
  bool has_box = false, has_metadata = false;
};

struct ObjectCount {
  int type = 0;
  int count = 0;
};

struct Frame {
  std::string context_name;
  std::vector<LaserCalibration> laser_calibrations;
  std::vector<ObjectCount> laser_object_counts;
  std::string time_of_day, location, weather;
  std::int64_t timestamp_micros = 0;
  Matrix4d pose{};  // vehicle -> global
  bool has_pose = false;
  std::vector<Laser> lasers;
  std::vector<Label> laser_labels;

  // The calibration of lidar `name`, or nullptr.
  const LaserCalibration* calibration(int name) const;
};

// Parses one serialized Frame. `where` names the file and record for the errors ("seg.tfrecord: record 3");
// InputError naming the message path and field for a malformed field (bad wire type, truncation, a
// transform that is not 16 values).
Frame parse_frame(std::string_view bytes, const std::string& where);

// Serializes a Frame (the fields above; what parse_frame reads back equal). Transforms and inclinations are
// written unpacked, as the real files store them.
std::string serialize_frame(const Frame& frame);

}  // namespace motionlab::data::waymo

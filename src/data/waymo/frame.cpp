#include "data/waymo/frame.hpp"

#include <fmt/format.h>

#include "data/waymo/wire.hpp"

namespace motionlab::data::waymo {
namespace {

// Field names per message, indexed by field number (spec: Waymo §2), for the errors.
constexpr const char* kFrameNames[] = {nullptr, "context", "timestamp_micros", "pose", "images", "lasers", "laser_labels"};
constexpr const char* kContextNames[] = {nullptr, "name", "camera_calibrations", "laser_calibrations", "stats"};
constexpr const char* kStatsNames[] = {nullptr, "laser_object_counts", "time_of_day", "location", "weather"};
constexpr const char* kCountNames[] = {nullptr, "type", "count"};
constexpr const char* kCalibrationNames[] = {nullptr, "name", "beam_inclinations", "beam_inclination_min",
                                             "beam_inclination_max", "extrinsic"};
constexpr const char* kTransformNames[] = {nullptr, "transform"};
constexpr const char* kLaserNames[] = {nullptr, "name", "ri_return1", "ri_return2"};
constexpr const char* kRangeImageNames[] = {nullptr, "range_image", "range_image_compressed", "camera_projection_compressed",
                                            "range_image_pose_compressed"};
constexpr const char* kLabelNames[] = {nullptr, "box", "metadata", "type", "id", "detection_difficulty_level",
                                       "tracking_difficulty_level", "num_lidar_points_in_box"};
constexpr const char* kBoxNames[] = {nullptr, "center_x", "center_y", "center_z", "width", "length", "height", "heading"};
constexpr const char* kMetadataNames[] = {nullptr, "speed_x", "speed_y", "accel_x", "accel_y", "speed_z", "accel_z"};

template <std::size_t N>
void name(WireReader& r, const char* const (&table)[N]) {
  r.names(table, static_cast<int>(N));
}

Matrix4d parse_transform(WireReader r) {
  name(r, kTransformNames);
  std::vector<double> v;
  while (r.next()) {
    if (r.field() == 1) {
      r.append(v);
      if (v.size() > 16) r.fail(fmt::format("more than 16 values"));
    } else {
      r.skip();
    }
  }
  if (v.size() != 16) r.fail(fmt::format("{} values, expected 16", v.size()));
  Matrix4d m{};
  for (int i = 0; i < 16; ++i) m[i] = v[i];
  return m;
}

LaserCalibration parse_calibration(WireReader r) {
  name(r, kCalibrationNames);
  LaserCalibration c;
  while (r.next()) {
    switch (r.field()) {
      case 1: c.name = r.int32(); break;
      case 2: r.append(c.beam_inclinations); break;
      case 3: c.beam_inclination_min = r.f64(); break;
      case 4: c.beam_inclination_max = r.f64(); break;
      case 5:
        c.extrinsic = parse_transform(r.message("extrinsic"));
        c.has_extrinsic = true;
        break;
      default: r.skip();
    }
  }
  return c;
}

void parse_stats(WireReader r, Frame& f) {
  name(r, kStatsNames);
  while (r.next()) {
    switch (r.field()) {
      case 1: {
        auto m = r.message(fmt::format("laser_object_counts[{}]", f.laser_object_counts.size()));
        name(m, kCountNames);
        ObjectCount c;
        while (m.next()) {
          if (m.field() == 1) c.type = m.int32();
          else if (m.field() == 2) c.count = m.int32();
          else m.skip();
        }
        f.laser_object_counts.push_back(c);
        break;
      }
      case 2: f.time_of_day = r.string(); break;
      case 3: f.location = r.string(); break;
      case 4: f.weather = r.string(); break;
      default: r.skip();
    }
  }
}

void parse_context(WireReader r, Frame& f) {
  name(r, kContextNames);
  while (r.next()) {
    switch (r.field()) {
      case 1: f.context_name = r.string(); break;
      case 3:
        f.laser_calibrations.push_back(
            parse_calibration(r.message(fmt::format("laser_calibrations[{}]", f.laser_calibrations.size()))));
        break;
      case 4: parse_stats(r.message("stats"), f); break;
      default: r.skip();
    }
  }
}

RangeImage parse_range_image(WireReader r) {
  name(r, kRangeImageNames);
  RangeImage ri;
  while (r.next()) {
    switch (r.field()) {
      case 2: ri.range_image_compressed = r.string(); break;
      case 4: ri.range_image_pose_compressed = r.string(); break;
      default: r.skip();
    }
  }
  return ri;
}

Laser parse_laser(WireReader r) {
  name(r, kLaserNames);
  Laser l;
  while (r.next()) {
    switch (r.field()) {
      case 1: l.name = r.int32(); break;
      case 2: l.ri_return1 = parse_range_image(r.message("ri_return1")); break;
      case 3: l.ri_return2 = parse_range_image(r.message("ri_return2")); break;
      default: r.skip();
    }
  }
  return l;
}

Label parse_label(WireReader r) {
  name(r, kLabelNames);
  Label l;
  while (r.next()) {
    switch (r.field()) {
      case 1: {
        auto b = r.message("box");
        name(b, kBoxNames);
        l.has_box = true;
        while (b.next()) {
          switch (b.field()) {
            case 1: l.box.center_x = b.f64(); break;
            case 2: l.box.center_y = b.f64(); break;
            case 3: l.box.center_z = b.f64(); break;
            case 4: l.box.width = b.f64(); break;
            case 5: l.box.length = b.f64(); break;
            case 6: l.box.height = b.f64(); break;
            case 7: l.box.heading = b.f64(); break;
            default: b.skip();
          }
        }
        break;
      }
      case 2: {
        auto m = r.message("metadata");
        name(m, kMetadataNames);
        l.has_metadata = true;
        while (m.next()) {
          switch (m.field()) {
            case 1: l.metadata.speed_x = m.f64(); break;
            case 2: l.metadata.speed_y = m.f64(); break;
            case 3: l.metadata.accel_x = m.f64(); break;
            case 4: l.metadata.accel_y = m.f64(); break;
            case 5: l.metadata.speed_z = m.f64(); break;
            case 6: l.metadata.accel_z = m.f64(); break;
            default: m.skip();
          }
        }
        break;
      }
      case 3: l.type = r.int32(); break;
      case 4: l.id = r.string(); break;
      case 7: l.num_lidar_points_in_box = r.int32(); break;
      case 13: l.num_top_lidar_points_in_box = r.int32(); break;
      default: r.skip();
    }
  }
  return l;
}

WireWriter transform_message(const Matrix4d& m) {
  WireWriter w;
  w.unpacked(1, std::vector<double>(m.begin(), m.end()));
  return w;
}

WireWriter range_image_message(const RangeImage& ri) {
  WireWriter w;
  if (!ri.range_image_compressed.empty()) w.bytes(2, ri.range_image_compressed);
  if (!ri.range_image_pose_compressed.empty()) w.bytes(4, ri.range_image_pose_compressed);
  return w;
}

}  // namespace

std::string laser_name(int name) {
  switch (name) {
    case kTop: return "TOP";
    case kFront: return "FRONT";
    case kSideLeft: return "SIDE_LEFT";
    case kSideRight: return "SIDE_RIGHT";
    case kRear: return "REAR";
    case kUnknownLaser: return "UNKNOWN";
    default: return fmt::format("laser {}", name);
  }
}

const LaserCalibration* Frame::calibration(int name) const {
  for (const auto& c : laser_calibrations)
    if (c.name == name) return &c;
  return nullptr;
}

Frame parse_frame(std::string_view bytes, const std::string& where) {
  WireReader r(bytes, where, "Frame");
  name(r, kFrameNames);
  Frame f;
  while (r.next()) {
    switch (r.field()) {
      case 1: parse_context(r.message("context"), f); break;
      case 2: f.timestamp_micros = r.int64(); break;
      case 3:
        f.pose = parse_transform(r.message("pose"));
        f.has_pose = true;
        break;
      case 5: f.lasers.push_back(parse_laser(r.message(fmt::format("lasers[{}]", f.lasers.size())))); break;
      case 6:
        f.laser_labels.push_back(parse_label(r.message(fmt::format("laser_labels[{}]", f.laser_labels.size()))));
        break;
      default: r.skip();
    }
  }
  return f;
}

std::string serialize_frame(const Frame& f) {
  WireWriter context;
  context.bytes(1, f.context_name);
  for (const auto& c : f.laser_calibrations) {
    WireWriter w;
    w.varint(1, static_cast<std::uint64_t>(c.name));
    w.unpacked(2, c.beam_inclinations);
    w.f64(3, c.beam_inclination_min);
    w.f64(4, c.beam_inclination_max);
    if (c.has_extrinsic) w.message(5, transform_message(c.extrinsic));
    context.message(3, w);
  }
  WireWriter stats;
  for (const auto& c : f.laser_object_counts) {
    WireWriter w;
    w.varint(1, static_cast<std::uint64_t>(c.type));
    w.varint(2, static_cast<std::uint64_t>(c.count));
    stats.message(1, w);
  }
  if (!f.time_of_day.empty()) stats.bytes(2, f.time_of_day);
  if (!f.location.empty()) stats.bytes(3, f.location);
  if (!f.weather.empty()) stats.bytes(4, f.weather);
  context.message(4, stats);

  WireWriter frame;
  frame.message(1, context);
  frame.int64(2, f.timestamp_micros);
  if (f.has_pose) frame.message(3, transform_message(f.pose));
  for (const auto& l : f.lasers) {
    WireWriter w;
    w.varint(1, static_cast<std::uint64_t>(l.name));
    if (!l.ri_return1.empty()) w.message(2, range_image_message(l.ri_return1));
    if (!l.ri_return2.empty()) w.message(3, range_image_message(l.ri_return2));
    frame.message(5, w);
  }
  for (const auto& l : f.laser_labels) {
    WireWriter w;
    if (l.has_box) {
      WireWriter b;
      b.f64(1, l.box.center_x);
      b.f64(2, l.box.center_y);
      b.f64(3, l.box.center_z);
      b.f64(4, l.box.width);
      b.f64(5, l.box.length);
      b.f64(6, l.box.height);
      b.f64(7, l.box.heading);
      w.message(1, b);
    }
    if (l.has_metadata) {
      WireWriter m;
      m.f64(1, l.metadata.speed_x);
      m.f64(2, l.metadata.speed_y);
      m.f64(3, l.metadata.accel_x);
      m.f64(4, l.metadata.accel_y);
      m.f64(5, l.metadata.speed_z);
      m.f64(6, l.metadata.accel_z);
      w.message(2, m);
    }
    w.varint(3, static_cast<std::uint64_t>(l.type));
    w.bytes(4, l.id);
    w.varint(7, static_cast<std::uint64_t>(static_cast<std::int64_t>(l.num_lidar_points_in_box)));
    if (l.num_top_lidar_points_in_box != 0)
      w.varint(13, static_cast<std::uint64_t>(static_cast<std::int64_t>(l.num_top_lidar_points_in_box)));
    frame.message(6, w);
  }
  return frame.str();
}

}  // namespace motionlab::data::waymo

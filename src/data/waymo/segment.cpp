#include "data/waymo/segment.hpp"

#include <cmath>
#include <map>

#include <fmt/format.h>

#include "data/waymo/tfrecord.hpp"

namespace motionlab::data::waymo {
namespace {

const char* type_name(int type) {
  switch (type) {
    case kVehicle: return "vehicle";
    case kPedestrian: return "pedestrian";
    case kSign: return "sign";
    case kCyclist: return "cyclist";
    default: return "unknown";
  }
}

}  // namespace

std::size_t for_each_frame(const std::filesystem::path& file,
                           const std::function<void(const Frame&, const std::string& where)>& visit) {
  TfRecordReader reader(file);
  std::string record;
  while (reader.next(record)) {
    const std::string where = reader.where();
    visit(parse_frame(record, where), where);
  }
  return reader.index();
}

std::string describe_segment(const std::filesystem::path& file, bool decode_points) {
  std::string out, context;
  std::int64_t first_us = 0;
  const std::size_t n = for_each_frame(file, [&](const Frame& f, const std::string& where) {
    if (context.empty()) {
      context = f.context_name;
      first_us = f.timestamp_micros;
      std::string cals;
      for (const auto& c : f.laser_calibrations)
        cals += fmt::format("{}{} ({})", cals.empty() ? "" : ", ", laser_name(c.name),
                            c.beam_inclinations.empty() ? "uniform beams" : fmt::format("{} beams", c.beam_inclinations.size()));
      out += fmt::format("context {}: lidars {}\n", f.context_name, cals.empty() ? "none" : cals);
    }
    std::map<std::string, int> types;
    for (const auto& l : f.laser_labels) ++types[type_name(l.type)];
    std::string labels;
    for (const auto& [t, k] : types) labels += fmt::format("{}{} {}", labels.empty() ? "" : ", ", t, k);
    std::string lasers;
    for (const auto& l : f.lasers)
      if (!l.ri_return1.empty()) lasers += (lasers.empty() ? "" : ", ") + laser_name(l.name);
    out += fmt::format("frame {}: t +{:.3f} s, pose ({:.2f}, {:.2f}, {:.2f}) yaw {:.3f}, range images: {}, {} labels{}\n",
                       where.substr(where.rfind(' ') + 1), double(f.timestamp_micros - first_us) * 1e-6, f.pose[3],
                       f.pose[7], f.pose[11], std::atan2(f.pose[4], f.pose[0]), lasers.empty() ? "none" : lasers,
                       f.laser_labels.size(), labels.empty() ? "" : " (" + labels + ")");
    if (decode_points && !lasers.empty()) {
      const WaymoPoints p = frame_points(f, where);
      std::map<int, std::pair<std::size_t, std::size_t>> per;
      for (std::size_t i = 0; i < p.size(); ++i) {
        auto& [all, nlz] = per[p.laser[i]];
        ++all;
        nlz += p.nlz[i] > 0 ? 1 : 0;
      }
      std::string s;
      for (const auto& [name, c] : per)
        s += fmt::format("{}{} {} ({} in no-label zones)", s.empty() ? "" : ", ", laser_name(name), c.first, c.second);
      out += fmt::format("  points: {} in all: {}\n", p.size(), s);
    }
  });
  return fmt::format("{}: {} frames\n", file.string(), n) + out;
}

}  // namespace motionlab::data::waymo

#include "data/waymo/segment.hpp"

#include <cmath>
#include <map>
#include <mutex>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/threads.hpp"
#include "data/waymo/prepare_waymo.hpp"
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

WaymoCheck check_waymo_folder(const std::filesystem::path& root, int threads) {
  const auto files = segment_files(root);
  struct Seg {
    std::size_t frames = 0, points = 0;
    std::map<int, std::size_t> per_lidar, types;
    std::string problem;
  };
  std::vector<Seg> segs(files.size());
  parallel_for(files.size(), threads, [&](std::size_t s) {
    try {
      segs[s].frames = for_each_frame(files[s], [&](const Frame& f, const std::string& where) {
        for (const auto& l : f.laser_labels) ++segs[s].types[l.type];
        const WaymoPoints p = frame_points(f, where);
        segs[s].points += p.size();
        for (const auto name : p.laser) ++segs[s].per_lidar[name];
      });
    } catch (const InputError& e) {
      segs[s].problem = e.what();
    }
  });
  WaymoCheck c;
  c.segments = files.size();
  std::map<std::string, std::size_t> per_folder;
  std::map<int, std::size_t> per_lidar, types;
  std::size_t points = 0;
  for (std::size_t s = 0; s < files.size(); ++s) {
    ++per_folder[files[s].parent_path() == root ? "." : files[s].parent_path().filename().string()];
    if (!segs[s].problem.empty()) {
      if (c.problems.size() < 20) c.problems.push_back(segs[s].problem);
      ++c.problem_count;
      continue;
    }
    c.frames += segs[s].frames;
    c.samples += sample_frames(int(segs[s].frames)).size();
    points += segs[s].points;
    for (const auto& [k, v] : segs[s].per_lidar) per_lidar[k] += v;
    for (const auto& [k, v] : segs[s].types) types[k] += v;
  }
  std::string folders, lidars, labels;
  for (const auto& [k, v] : per_folder) folders += fmt::format("{}{} {}", folders.empty() ? "" : ", ", k, v);
  const double frames = double(std::max<std::size_t>(1, c.frames));
  for (const auto& [k, v] : per_lidar) lidars += fmt::format("{}{} {:.0f}", lidars.empty() ? "" : ", ", laser_name(k), double(v) / frames);
  for (const auto& [k, v] : types) labels += fmt::format("{}{} {:.1f}", labels.empty() ? "" : ", ", type_name(k), double(v) / frames);
  c.summary = fmt::format("{}: {} Waymo segments ({}), {} frames, {} samples (a sample every 10 frames)\n", root.string(),
                          c.segments, folders, c.frames, c.samples);
  c.summary += fmt::format("points per frame: {:.0f} (first returns, all lidars: {})\n", double(points) / frames,
                           lidars.empty() ? "none" : lidars);
  c.summary += fmt::format("labels per frame: {}\n", labels.empty() ? "none" : labels);
  return c;
}

}  // namespace motionlab::data::waymo

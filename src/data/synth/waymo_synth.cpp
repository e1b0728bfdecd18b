#include "data/synth/waymo_synth.hpp"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/progress.hpp"
#include "core/signals.hpp"
#include "core/strings.hpp"
#include "core/threads.hpp"
#include "data/synth/lidar.hpp"
#include "data/waymo/range_image.hpp"
#include "data/waymo/tfrecord.hpp"

namespace fs = std::filesystem;

namespace motionlab::data::synth {
namespace {

constexpr std::int64_t kFrameMicros = 100000;  // 10 Hz
constexpr double kLabelRange = 75.0;            // labels of every agent this close to the vehicle

waymo::Matrix4d to_array(const Eigen::Matrix4d& m) {
  waymo::Matrix4d a{};
  for (int i = 0; i < 16; ++i) a[i] = m(i / 4, i % 4);
  return a;
}

Eigen::Matrix4d pose_matrix(const EgoPose& ego) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = ego.rotation;
  m.topRightCorner<3, 1>() = ego.translation;
  return m;
}

double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

int label_type(const Agent& a) {
  if (a.label == cls::kBicycle) return waymo::kCyclist;
  if (a.category.rfind("vehicle.", 0) == 0) return waymo::kVehicle;
  if (a.category.rfind("human.", 0) == 0) return waymo::kPedestrian;
  if (a.category == "movable_object.trafficcone") return waymo::kSign;  // Waymo has no cone: "others"
  return waymo::kTypeUnknown;
}

}  // namespace

std::vector<double> WaymoLidarSpec::inclinations() const {
  std::vector<double> inc(static_cast<std::size_t>(beams));
  for (int k = 0; k < beams; ++k) {
    const double u = beams > 1 ? double(k) / double(beams - 1) : 0.5;
    inc[std::size_t(k)] = inclination_min + (inclination_max - inclination_min) * std::pow(u, 0.8);
  }
  return inc;
}

Eigen::Matrix4d WaymoLidarSpec::extrinsic() const {
  Eigen::Matrix4d e = Eigen::Matrix4d::Identity();
  e.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  e.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, z);
  return e;
}

SensorPose WaymoLidarSpec::sensor(const EgoPose& ego) const {
  const Eigen::Matrix4d e = extrinsic();
  SensorPose s;
  s.R = ego.rotation * e.topLeftCorner<3, 3>();
  s.t = ego.rotation * e.topRightCorner<3, 1>() + ego.translation;
  return s;
}

LidarSpec WaymoLidarSpec::caster_spec(const LidarSpec& profile) const {
  LidarSpec spec = profile;
  spec.azimuth_steps = columns;
  spec.max_range = max_range;
  spec.ego_roof = false;
  return spec;
}

std::string waymo_context_name(std::uint64_t seed, int scene) { return fmt::format("{}_{:04d}_synth", seed, scene + 1); }

std::string waymo_segment_name(std::uint64_t seed, int scene) {
  return "segment-" + waymo_context_name(seed, scene) + "_with_camera_labels";
}

waymo::Frame waymo_frame(const World& world, const SynthOptions& opt, const SynthProfile& prof, int scene, int i,
                         const WaymoLidarSpec& lidar, std::uint64_t* points) {
  const double t = double(i) * double(kFrameMicros) * 1e-6;
  const EgoPose ego = world.ego_pose(t);
  const Eigen::Matrix4d pose = pose_matrix(ego), ext = lidar.extrinsic();
  waymo::Frame f;
  f.context_name = waymo_context_name(opt.seed, scene);
  f.time_of_day = "Day", f.location = "location_synth", f.weather = "sunny";
  f.timestamp_micros = 1500000000000000ll + std::int64_t(scene) * 1000000000ll + std::int64_t(i) * kFrameMicros;
  f.pose = to_array(pose);
  f.has_pose = true;
  waymo::LaserCalibration cal;
  cal.name = waymo::kTop;
  cal.beam_inclinations = lidar.inclinations();
  cal.beam_inclination_min = lidar.inclination_min;
  cal.beam_inclination_max = lidar.inclination_max;
  cal.extrinsic = to_array(ext);
  cal.has_extrinsic = true;
  f.laser_calibrations = {cal};

  // The TOP range image: every ray at the frame's instant, so every pixel's pose is the frame's pose.
  const LidarSpec spec = lidar.caster_spec(prof.lidar);
  const Caster caster(world, t, lidar.sensor(ego), spec);
  const int H = lidar.beams, W = lidar.columns;
  const double az_corr = std::atan2(ext(1, 0), ext(0, 0));
  const std::vector<double>& inc = cal.beam_inclinations;
  std::uint64_t rng = sweep_seed(opt.seed ^ 0x3a7e0ull, scene, i);
  waymo::MatrixFloat image, pixel_pose;
  image.dims = {H, W, 4};
  image.data.resize(std::size_t(H) * W * 4);
  pixel_pose.dims = {H, W, 6};
  pixel_pose.data.resize(std::size_t(H) * W * 6);
  const Eigen::Matrix3d& R = ego.rotation;
  const float pose6[6] = {float(std::atan2(R(2, 1), R(2, 2))), float(-std::asin(std::clamp(R(2, 0), -1.0, 1.0))),
                          float(std::atan2(R(1, 0), R(0, 0))), float(ego.translation.x()), float(ego.translation.y()),
                          float(ego.translation.z())};
  std::vector<int> hits(world.agents().size(), 0);
  for (int r = 0; r < H; ++r) {
    const double in = inc[std::size_t(H - 1 - r)];
    for (int c = 0; c < W; ++c) {
      const double az = M_PI * (1.0 - (2.0 * c + 1.0) / W) - az_corr;
      const Eigen::Vector3d ds(std::cos(az) * std::cos(in), std::sin(az) * std::cos(in), std::sin(in));
      const RayReturn ret = simulate_ray(caster, spec, ds, rng);
      float* px = &image.data[(std::size_t(r) * W + c) * 4];
      px[0] = ret.range > 0 ? float(ret.range) : -1.0f;
      px[1] = ret.range > 0 ? ret.intensity / 255.0f : 0.0f;
      px[2] = 0.0f;
      px[3] = -1.0f;  // no no-label zones in the synthetic world
      std::copy(pose6, pose6 + 6, &pixel_pose.data[(std::size_t(r) * W + c) * 6]);
      if (ret.range > 0 && ret.agent >= 0) ++hits[std::size_t(ret.agent)];
      if (ret.range > 0 && points) ++*points;
    }
  }
  waymo::Laser top;
  top.name = waymo::kTop;
  top.ri_return1.range_image_compressed = waymo::zlib_deflate(waymo::serialize_matrix_float(image));
  top.ri_return1.range_image_pose_compressed = waymo::zlib_deflate(waymo::serialize_matrix_float(pixel_pose));
  f.lasers = {top};

  // Labels: every agent within range, in the vehicle frame, with its velocity there and a stable id.
  const Eigen::Matrix3d Rt = ego.rotation.transpose();
  const double ego_yaw = std::atan2(R(1, 0), R(0, 0));
  std::map<int, int> counts;
  for (std::size_t a = 0; a < world.agents().size(); ++a) {
    const Agent& ag = world.agents()[a];
    const int type = label_type(ag);
    const AgentPose p = world.agent_pose(a, t);
    if ((p.center.head<2>() - ego.translation.head<2>()).norm() > kLabelRange || type == waymo::kTypeUnknown) continue;
    const double dt = 0.05;
    const AgentPose p0 = world.agent_pose(a, std::max(0.0, t - dt)), p1 = world.agent_pose(a, t + dt);
    const Eigen::Vector3d v = Rt * (p1.center - p0.center) / (t + dt - std::max(0.0, t - dt));
    const Eigen::Vector3d c = Rt * (p.center - ego.translation);
    waymo::Label l;
    l.has_box = l.has_metadata = true;
    l.box = {c.x(), c.y(), c.z(), ag.size.x(), ag.size.y(), ag.size.z(), wrap_angle(p.yaw - ego_yaw)};
    l.metadata.speed_x = v.x(), l.metadata.speed_y = v.y(), l.metadata.speed_z = v.z();
    l.type = type;
    l.id = fmt::format("synth-{:04d}-{:04d}", scene + 1, a);
    l.num_lidar_points_in_box = l.num_top_lidar_points_in_box = hits[a];
    f.laser_labels.push_back(std::move(l));
    ++counts[type];
  }
  for (const auto& [type, n] : counts) f.laser_object_counts.push_back({type, n});
  return f;
}

SynthSummary generate_waymo_dataset(const SynthOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  const SynthProfile& prof = synth_profiles().get(opt.profile);
  const int scenes = scene_count(opt, prof);
  StagedFolder staged(opt.out, opt.overwrite);
  const fs::path tmp = staged.path();
  fs::create_directories(tmp / "training");
  fs::create_directories(tmp / "validation");
  const WaymoLidarSpec lidar;
  const int frames = int(std::floor(prof.duration_s * 10.0 + 1e-9)) + 1;
  const SplitCounts counts = split_counts(prof, scenes);
  std::unique_ptr<Progress> progress;
  if (opt.progress) {
    ProgressOptions po;
    po.unit = "frames";
    progress = std::make_unique<Progress>("synth waymo " + opt.profile, std::int64_t(scenes) * frames, po);
  }
  struct Out {
    std::uint64_t points = 0, bytes = 0;
    int labels = 0;
  };
  std::vector<Out> outs(static_cast<std::size_t>(scenes));
  std::atomic<int> done{0};
  parallel_for(std::size_t(scenes), ThreadBudget::resolve(opt.threads).total, [&](std::size_t s) {
    throw_if_stopped("data synth: " + std::to_string(done.load()) + " of " + std::to_string(scenes) +
                     " scenes generated, nothing written to " + staged.target().string() + "; run it again");
    const World world(scene_seed(opt.seed, int(s)), [&] {
      SceneOptions so = prof.scene;
      so.duration_s = prof.duration_s;
      return so;
    }());
    std::vector<std::string> records;
    for (int i = 0; i < frames; ++i) {
      const waymo::Frame f = waymo_frame(world, opt, prof, int(s), i, lidar, &outs[s].points);
      outs[s].labels += int(f.laser_labels.size());
      records.push_back(waymo::serialize_frame(f));
      if (progress) progress->advance();
    }
    const std::string bytes = waymo::join_tfrecords(records);
    const bool test = int(s) >= counts.train + counts.val;
    write_file_atomic(tmp / (test ? "validation" : "training") / (waymo_segment_name(opt.seed, int(s)) + ".tfrecord"), bytes);
    outs[s].bytes = bytes.size();
    ++done;
  });
  if (progress) progress->finish();

  SynthSummary sum;
  sum.scenes = scenes;
  std::string split = "# synthetic Waymo split: indices into the segments sorted by folder (training/, then validation/) and\n"
                      "# name. train " + std::to_string(counts.train) + ", val " + std::to_string(counts.val) + ", test " +
                      std::to_string(counts.test) + " (the test segments are in validation/, as the paper tests on WOD validation).\n";
  const auto line = [&](const char* name, int from, int to, std::vector<std::string>& names) {
    split += std::string(name) + ":";
    for (int i = from; i < to; ++i) {
      names.push_back(waymo_segment_name(opt.seed, i));
      split += " " + std::to_string(i);
    }
    split += "\n";
  };
  line("train", 0, counts.train, sum.split_train);
  line("val", counts.train, counts.train + counts.val, sum.split_val);
  line("test", counts.train + counts.val, scenes, sum.split_test);
  write_file_atomic(tmp / "splits.txt", split);
  for (const auto& o : outs) sum.bytes += o.bytes, sum.annotations += o.labels, sum.points += o.points;
  sum.sweeps = sum.keyframes = scenes * frames;
  const nlohmann::ordered_json info{{"generator", "motionlab data synth"}, {"format", "waymo"}, {"profile", opt.profile},
                                    {"seed", opt.seed}, {"scenes", scenes}, {"duration_s", prof.duration_s},
                                    {"frame_rate_hz", 10}, {"beams", lidar.beams}, {"columns", lidar.columns},
                                    {"max_range", lidar.max_range}};
  write_file_atomic(tmp / "synth.json", info.dump(2) + "\n");
  staged.commit();
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return sum;
}

}  // namespace motionlab::data::synth

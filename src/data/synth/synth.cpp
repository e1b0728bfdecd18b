#include "data/synth/synth.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <signal.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/signals.hpp"
#include "core/strings.hpp"
#include "core/fs.hpp"
#include "core/progress.hpp"
#include "core/sha256.hpp"
#include "core/threads.hpp"
#include "data/synth/waymo_synth.hpp"
#include "geometry/transform.hpp"

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

namespace motionlab::data::synth {

const Registry<SynthProfile>& synth_profiles() {
  static const Registry<SynthProfile>* reg = [] {
    auto* r = new Registry<SynthProfile>("synth profile");
    SynthProfile tiny;
    tiny.name = "tiny";
    tiny.scenes = 3;
    tiny.duration_s = 5.0;
    tiny.lidar.azimuth_steps = 270;
    tiny.lidar.max_range = 40.0;
    tiny.scene.moving_vehicles = 7, tiny.scene.parked_vehicles = 5, tiny.scene.pedestrians = 8;
    tiny.doc = "3 scenes x 5 s, a 270-step LiDAR to 40 m: seconds, for tests";
    r->add("tiny", tiny.doc, tiny);
    SynthProfile cpu;
    cpu.name = "cpu";
    // 96 scenes: train 26 / val 10 / test 60. The test split's size sets how many moving objects the slow and
    // fast errors average over (3 test scenes gave 210 slow cells and a seed-to-seed std of 16 %, 10 about
    // 7 %); 60 keep the evaluation's own noise (a bootstrap over the test scenes) under a quarter of the
    // seed-to-seed spread (docs/findings.md). The cpu experiment profile draws 128 training samples per
    // epoch from the 26 train scenes' 390, so a job's training cost does not grow with the test split.
    cpu.scenes = 96;
    cpu.val_scenes = 10, cpu.test_scenes = 60;
    cpu.duration_s = 10.0;
    cpu.lidar.azimuth_steps = 600;
    // Denser traffic than a typical city street: the CPU budget sees ~100x fewer samples than nuScenes,
    // so moving objects must be common enough for the self-supervised signal to show within minutes.
    cpu.scene.moving_vehicles = 26, cpu.scene.cyclists = 8, cpu.scene.pedestrians = 24, cpu.scene.parked_vehicles = 4,
    cpu.scene.cones = 2;
    cpu.doc = "96 scenes x 10 s (train 26, val 10, test 60), 32 beams x 600 steps (0.6 deg; ~19000 sweeps, ~6.5 GB): the CPU ablations";
    r->add("cpu", cpu.doc, cpu);
    SynthProfile paper;
    paper.name = "paper";
    paper.scenes = 120;
    paper.duration_s = 20.0;
    paper.doc = "120 scenes x 20 s, nuScenes-like scene length (~48k sweeps, ~30 GB)";
    r->add("paper", paper.doc, paper);
    register_listing("synth profile", [r] { return r->listing(); });
    return r;
  }();
  return *reg;
}

std::uint64_t scene_seed(std::uint64_t seed, int scene) {
  std::uint64_t s = seed * 1000003ull + std::uint64_t(scene) * 7919ull + 0xA5A5ull;
  return splitmix64(s);
}

std::uint64_t sweep_seed(std::uint64_t seed, int scene, int sweep) {
  return scene_seed(seed ^ 0x5eedull, scene * 100000 + sweep);
}

SensorPose lidar_mount() {
  // nuScenes LIDAR_TOP: translation (0.943, 0, 1.84) in the ego frame, yaw -90 degrees (sensor y = ego x).
  SensorPose m;
  m.t = Eigen::Vector3d(0.943, 0.0, 1.84);
  m.R << 0, 1, 0,  //
      -1, 0, 0,    //
      0, 0, 1;
  return m;
}

SensorPose sensor_pose(const EgoPose& ego) {
  const SensorPose m = lidar_mount();
  SensorPose s;
  s.R = ego.rotation * m.R;
  s.t = ego.rotation * m.t + ego.translation;
  return s;
}

namespace {

constexpr int kSweepsPerKeyframe = 10;
constexpr std::int64_t kSweepMicros = 50000;
constexpr double kAnnotationRange = 60.0;

// The 32 nuScenes-lidarseg classes in index order (spec section 4).
const char* const kClassNames[32] = {
    "noise", "animal", "human.pedestrian.adult", "human.pedestrian.child", "human.pedestrian.construction_worker",
    "human.pedestrian.personal_mobility", "human.pedestrian.police_officer", "human.pedestrian.stroller",
    "human.pedestrian.wheelchair", "movable_object.barrier", "movable_object.debris",
    "movable_object.pushable_pullable", "movable_object.trafficcone", "static_object.bicycle_rack", "vehicle.bicycle",
    "vehicle.bus.bendy", "vehicle.bus.rigid", "vehicle.car", "vehicle.construction", "vehicle.emergency.ambulance",
    "vehicle.emergency.police", "vehicle.motorcycle", "vehicle.trailer", "vehicle.truck", "flat.driveable_surface",
    "flat.other", "flat.sidewalk", "flat.terrain", "static.manmade", "static.other", "static.vegetation",
    "vehicle.ego"};

struct Tokens {
  std::uint64_t seed;
  std::string operator()(const std::string& kind, int scene, std::int64_t i) const {
    return sha256_hex(std::to_string(seed) + "/" + kind + "/" + std::to_string(scene) + "/" + std::to_string(i))
        .substr(0, 32);
  }
  static std::string named(const std::string& name) { return sha256_hex("synth/" + name).substr(0, 32); }
};

ojson vec(const Eigen::Vector3d& v) { return ojson::array({v.x(), v.y(), v.z()}); }
ojson quat(const Eigen::Matrix3d& R) {
  const auto q = geometry::quaternion_of(R);
  return ojson::array({q[0], q[1], q[2], q[3]});
}

struct SceneOutput {
  ojson scene, log, calibrated_sensor;
  std::vector<ojson> samples, sample_data, ego_poses, annotations, instances, lidarseg;
  int sweeps = 0, keyframes = 0;
  std::uint64_t points = 0, bytes = 0;
};

void write_binary(const fs::path& path, const void* data, std::size_t bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(static_cast<const char*>(data), std::streamsize(bytes));
  if (!f) throw RuntimeFailure(path.string() + ": write failed");
}

SceneOutput simulate_scene(const SynthOptions& opt, const SynthProfile& prof, int scene, const fs::path& root,
                           Progress* progress) {
  const Tokens tok{opt.seed};
  const World world(scene_seed(opt.seed, scene), [&] {
    SceneOptions so = prof.scene;
    so.duration_s = prof.duration_s;
    return so;
  }());
  SceneOutput out;
  const int keyframes = int(std::floor(prof.duration_s * 2.0 + 1e-9)) + 1;
  const int sweeps = (keyframes - 1) * kSweepsPerKeyframe + 1;
  char name[32];
  std::snprintf(name, sizeof name, "scene-%04d", scene + 1);
  const std::string scene_name = name;
  const std::string log_name = "n000-synth-" + scene_name;
  const std::string scene_token = tok("scene", scene, 0), log_token = tok("log", scene, 0);
  const std::string cs_token = tok("calibrated_sensor", scene, 0);
  const std::int64_t t0 = 1530000000000000ll + std::int64_t(scene) * 1000000000ll;
  const SensorPose mount = lidar_mount();

  out.log = ojson{{"token", log_token},       {"logfile", log_name},  {"vehicle", "synth"},
                  {"date_captured", "2026-01-01"}, {"location", "synthetic"}};
  out.calibrated_sensor = ojson{{"token", cs_token},
                                {"sensor_token", Tokens::named("sensor/LIDAR_TOP")},
                                {"translation", vec(mount.t)},
                                {"rotation", quat(mount.R)},
                                {"camera_intrinsic", ojson::array()}};
  // Per agent, the annotation rows in keyframe order (for prev/next and the instance table).
  std::vector<std::vector<std::size_t>> agent_annotations(world.agents().size());
  std::vector<std::int64_t> annotation_agent;

  for (int i = 0; i < sweeps; ++i) {
    const double t = double(i) * double(kSweepMicros) * 1e-6;
    const std::int64_t ts = t0 + std::int64_t(i) * kSweepMicros;
    const bool key = i % kSweepsPerKeyframe == 0;
    const int k_next = (i + kSweepsPerKeyframe - 1) / kSweepsPerKeyframe;  // the keyframe at or after sweep i
    const EgoPose ego = world.ego_pose(t);
    const SensorPose sensor = sensor_pose(ego);
    const Sweep sw = simulate_sweep(world, t, sensor, prof.lidar, sweep_seed(opt.seed, scene, i));

    const std::string sd_token = tok("sample_data", scene, i);
    const std::string rel = std::string(key ? "samples" : "sweeps") + "/LIDAR_TOP/" + log_name + "__LIDAR_TOP__" +
                            std::to_string(ts) + ".pcd.bin";
    write_binary(root / rel, sw.points.data(), sw.points.size() * sizeof(float));
    out.points += sw.size();
    out.bytes += sw.points.size() * sizeof(float);
    const std::string ep_token = tok("ego_pose", scene, i);
    out.ego_poses.push_back(ojson{{"token", ep_token},
                                  {"timestamp", ts},
                                  {"rotation", quat(ego.rotation)},
                                  {"translation", vec(ego.translation)}});
    out.sample_data.push_back(ojson{{"token", sd_token},
                                    {"sample_token", tok("sample", scene, k_next)},
                                    {"ego_pose_token", ep_token},
                                    {"calibrated_sensor_token", cs_token},
                                    {"timestamp", ts},
                                    {"fileformat", "pcd"},
                                    {"is_key_frame", key},
                                    {"height", 0},
                                    {"width", 0},
                                    {"filename", rel},
                                    {"prev", i > 0 ? tok("sample_data", scene, i - 1) : ""},
                                    {"next", i + 1 < sweeps ? tok("sample_data", scene, i + 1) : ""}});
    if (key) {
      const int k = i / kSweepsPerKeyframe;
      const std::string sample_token = tok("sample", scene, k);
      out.samples.push_back(ojson{{"token", sample_token},
                                  {"timestamp", ts},
                                  {"prev", k > 0 ? tok("sample", scene, k - 1) : ""},
                                  {"next", k + 1 < keyframes ? tok("sample", scene, k + 1) : ""},
                                  {"scene_token", scene_token}});
      const std::string seg_rel = "lidarseg/" + opt.version + "/" + sd_token + "_lidarseg.bin";
      write_binary(root / seg_rel, sw.labels.data(), sw.labels.size());
      out.bytes += sw.labels.size();
      out.lidarseg.push_back(ojson{{"token", tok("lidarseg", scene, k)}, {"sample_data_token", sd_token}, {"filename", seg_rel}});
      std::vector<int> pts(world.agents().size(), 0);
      for (auto a : sw.agents)
        if (a >= 0) ++pts[std::size_t(a)];
      // Every agent within range is annotated (boxes in the global frame), visible or not.
      for (std::size_t a = 0; a < world.agents().size(); ++a) {
        const AgentPose pose = world.agent_pose(a, t);
        if ((pose.center.head<2>() - ego.translation.head<2>()).norm() > kAnnotationRange) continue;
        const Agent& ag = world.agents()[a];
        const double dt = 0.25;
        const double speed = std::abs(ag.distance_at(t + dt) - ag.distance_at(std::max(0.0, t - dt))) /
                             (t + dt - std::max(0.0, t - dt));
        const bool vehicle = ag.category.rfind("vehicle.", 0) == 0, ped = ag.category.rfind("human.", 0) == 0;
        ojson attrs = ojson::array();
        if (ag.label == cls::kBicycle) attrs.push_back(Tokens::named("attribute/cycle.with_rider"));
        else if (vehicle) attrs.push_back(Tokens::named(speed > 0.1 ? "attribute/vehicle.moving" : ag.v0 > 0 ? "attribute/vehicle.stopped" : "attribute/vehicle.parked"));
        else if (ped) attrs.push_back(Tokens::named(speed > 0.1 ? "attribute/pedestrian.moving" : "attribute/pedestrian.standing"));
        Eigen::Matrix3d R = Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const std::int64_t idx = std::int64_t(annotation_agent.size());
        agent_annotations[a].push_back(std::size_t(idx));
        annotation_agent.push_back(std::int64_t(a));
        out.annotations.push_back(ojson{{"token", tok("sample_annotation", scene, idx)},
                                        {"sample_token", sample_token},
                                        {"instance_token", tok("instance", scene, std::int64_t(a))},
                                        {"visibility_token", pts[a] > 0 ? "4" : "1"},
                                        {"attribute_tokens", attrs},
                                        {"translation", vec(pose.center)},
                                        {"size", vec(ag.size)},
                                        {"rotation", quat(R)},
                                        {"prev", ""},
                                        {"next", ""},
                                        {"num_lidar_pts", pts[a]},
                                        {"num_radar_pts", 0}});
      }
      ++out.keyframes;
    }
    ++out.sweeps;
    if (progress) progress->advance();
  }
  for (std::size_t a = 0; a < agent_annotations.size(); ++a) {
    const auto& rows = agent_annotations[a];
    if (rows.empty()) continue;
    for (std::size_t j = 0; j < rows.size(); ++j) {
      if (j > 0) out.annotations[rows[j]]["prev"] = out.annotations[rows[j - 1]]["token"];
      if (j + 1 < rows.size()) out.annotations[rows[j]]["next"] = out.annotations[rows[j + 1]]["token"];
    }
    out.instances.push_back(ojson{{"token", tok("instance", scene, std::int64_t(a))},
                                  {"category_token", Tokens::named("category/" + world.agents()[a].category)},
                                  {"nbr_annotations", rows.size()},
                                  {"first_annotation_token", out.annotations[rows.front()]["token"]},
                                  {"last_annotation_token", out.annotations[rows.back()]["token"]}});
  }
  out.scene = ojson{{"token", scene_token},
                    {"log_token", log_token},
                    {"nbr_samples", keyframes},
                    {"first_sample_token", tok("sample", scene, 0)},
                    {"last_sample_token", tok("sample", scene, keyframes - 1)},
                    {"name", scene_name},
                    {"description", "synthetic driving scene"}};
  return out;
}

void write_table(const fs::path& dir, const std::string& name, const ojson& rows) {
  write_file_atomic(dir / (name + ".json"), rows.dump(1));
}

}  // namespace

int scene_count(const SynthOptions& opt, const SynthProfile& prof) {
  const int scenes = opt.scenes > 0 ? opt.scenes : prof.scenes;
  if (opt.scenes < 0 || scenes > 5000) {
    throw InputError("--scenes: " + std::to_string(opt.scenes) + " is out of range (1..5000)");
  }
  if (scenes < 3) throw InputError("--scenes: at least 3 scenes are needed (one each for train, val and test)");
  return scenes;
}

SplitCounts split_counts(const SynthProfile& prof, int scenes) {
  const bool fixed = scenes == prof.scenes && prof.val_scenes > 0 && prof.test_scenes > 0;
  SplitCounts c;
  c.test = fixed ? prof.test_scenes : std::max(1, int(std::lround(0.25 * scenes)));
  c.val = fixed ? prof.val_scenes : std::max(1, int(std::lround(0.1 * scenes)));
  c.train = scenes - c.test - c.val;
  return c;
}

StagedFolder::StagedFolder(const fs::path& requested, bool overwrite) {
  out_ = fs::absolute(requested).lexically_normal();
  const fs::path& out = out_;
  if (out.filename().empty()) throw InputError("--out: not a folder name: " + requested.string());
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out)) throw InputError(out.string() + ": exists and is not a folder");
    if (!fs::is_empty(out) && !overwrite) {
      throw InputError(out.string() + ": folder is not empty (use --overwrite to replace it)");
    }
  }
  tmp_ = out.parent_path() / ("." + out.filename().string() + ".tmp-" + std::to_string(::getpid()));
  fs::create_directories(out.parent_path(), ec);
  // Partial datasets of a killed synth of the same folder (".<name>.tmp-<pid>", the pid gone) go first.
  for (const auto& e : fs::directory_iterator(out.parent_path(), ec)) {
    const std::string n = e.path().filename().string(), prefix = "." + out.filename().string() + ".tmp-";
    if (n.rfind(prefix, 0) != 0 || n.size() == prefix.size() || n.find_first_not_of("0123456789", prefix.size()) != std::string::npos) continue;
    const long pid = std::atol(n.c_str() + prefix.size());
    std::error_code e2;
    if (pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH && e.is_directory(e2) && !e.is_symlink(e2)) {
      fs::remove_all(e.path(), e2);
      spdlog::info("{}: removed the partial dataset of a killed synth", e.path().string());
    }
  }
  fs::remove_all(tmp_, ec);
  if (!fs::create_directories(tmp_, ec) || ec) {
    throw InputError(out.parent_path().string() + ": cannot create the output folder here (" + ec.message() + ")");
  }
}

StagedFolder::~StagedFolder() {
  std::error_code e;
  if (!committed_ && !tmp_.empty()) fs::remove_all(tmp_, e);
}

void StagedFolder::commit() {
  // Swap into place: an old folder is moved aside first and deleted only once the new one is there.
  const fs::path old = out_.parent_path() / ("." + out_.filename().string() + ".old-" + std::to_string(::getpid()));
  if (fs::exists(out_)) fs::rename(out_, old);
  fs::rename(tmp_, out_);
  committed_ = true;
  std::error_code ec;
  fs::remove_all(old, ec);
}

SynthSummary generate_dataset(const SynthOptions& opt) {
  if (opt.format == "waymo") return generate_waymo_dataset(opt);
  if (opt.format != "nuscenes") throw InputError("--format: '" + opt.format + "' is not a dataset format (nuscenes, waymo)");
  const auto start = std::chrono::steady_clock::now();
  const SynthProfile& prof = synth_profiles().get(opt.profile);
  const int scenes = scene_count(opt, prof);
  check_name("--version", opt.version);  // a folder name inside the dataset
  StagedFolder staged(opt.out, opt.overwrite);
  const fs::path out = staged.target(), tmp = staged.path();

  for (const char* d : {"samples/LIDAR_TOP", "sweeps/LIDAR_TOP"}) fs::create_directories(tmp / d);
  fs::create_directories(tmp / "lidarseg" / opt.version);
  fs::create_directories(tmp / opt.version);

  const int keyframes = int(std::floor(prof.duration_s * 2.0 + 1e-9)) + 1;
  const int sweeps_per_scene = (keyframes - 1) * kSweepsPerKeyframe + 1;
  std::unique_ptr<Progress> progress;
  if (opt.progress) {
    ProgressOptions po;
    po.unit = "sweeps";
    progress = std::make_unique<Progress>("synth " + opt.profile, std::int64_t(scenes) * sweeps_per_scene, po);
  }
  std::vector<SceneOutput> outputs(static_cast<std::size_t>(scenes));
  std::atomic<int> done{0};
  parallel_for(std::size_t(scenes), ThreadBudget::resolve(opt.threads).total, [&](std::size_t s) {
    // SIGTERM / SIGINT: stop between scenes; the partial dataset is removed on the way out.
    throw_if_stopped("data synth: " + std::to_string(done.load()) + " of " + std::to_string(scenes) +
                     " scenes generated, nothing written to " + out.string() + "; run it again");
    outputs[s] = simulate_scene(opt, prof, int(s), tmp, progress.get());
    ++done;
  });
  if (progress) progress->finish();

  SynthSummary sum;
  ojson scene = ojson::array(), log = ojson::array(), sample = ojson::array(), sd = ojson::array(),
        ego = ojson::array(), cs = ojson::array(), ann = ojson::array(), inst = ojson::array(), seg = ojson::array();
  for (auto& o : outputs) {
    scene.push_back(o.scene), log.push_back(o.log), cs.push_back(o.calibrated_sensor);
    for (auto& r : o.samples) sample.push_back(std::move(r));
    for (auto& r : o.sample_data) sd.push_back(std::move(r));
    for (auto& r : o.ego_poses) ego.push_back(std::move(r));
    for (auto& r : o.annotations) ann.push_back(std::move(r));
    for (auto& r : o.instances) inst.push_back(std::move(r));
    for (auto& r : o.lidarseg) seg.push_back(std::move(r));
    sum.sweeps += o.sweeps, sum.keyframes += o.keyframes, sum.points += o.points, sum.bytes += o.bytes;
  }
  sum.scenes = scenes;
  sum.annotations = int(ann.size());
  ojson category = ojson::array(), attribute = ojson::array(), visibility = ojson::array(), sensor = ojson::array();
  for (int i = 0; i < 32; ++i) {
    category.push_back(ojson{{"token", Tokens::named(std::string("category/") + kClassNames[i])},
                             {"name", kClassNames[i]},
                             {"description", ""},
                             {"index", i}});
  }
  for (const char* a : {"vehicle.moving", "vehicle.stopped", "vehicle.parked", "cycle.with_rider", "cycle.without_rider",
                        "pedestrian.moving", "pedestrian.standing", "pedestrian.sitting_lying_down"}) {
    attribute.push_back(ojson{{"token", Tokens::named(std::string("attribute/") + a)}, {"name", a}, {"description", ""}});
  }
  const char* levels[4] = {"v0-40", "v40-60", "v60-80", "v80-100"};
  for (int i = 0; i < 4; ++i) {
    visibility.push_back(ojson{{"description", std::string("visibility of whole object is ") + levels[i]},
                               {"token", std::to_string(i + 1)},
                               {"level", levels[i]}});
  }
  sensor.push_back(ojson{{"token", Tokens::named("sensor/LIDAR_TOP")}, {"channel", "LIDAR_TOP"}, {"modality", "lidar"}});
  const fs::path tables = tmp / opt.version;
  write_table(tables, "scene", scene);
  write_table(tables, "log", log);
  write_table(tables, "sample", sample);
  write_table(tables, "sample_data", sd);
  write_table(tables, "ego_pose", ego);
  write_table(tables, "calibrated_sensor", cs);
  write_table(tables, "sensor", sensor);
  write_table(tables, "instance", inst);
  write_table(tables, "category", category);
  write_table(tables, "attribute", attribute);
  write_table(tables, "visibility", visibility);
  write_table(tables, "sample_annotation", ann);
  write_table(tables, "lidarseg", seg);
  write_table(tables, "map", ojson::array());

  // Splits by scene index (the position in scene.json), in the format of the MotionNet split file.
  const SplitCounts counts = split_counts(prof, scenes);
  const int n_train = counts.train, n_val = counts.val;
  std::string split = "# synthetic split: indices into scene.json. train " + std::to_string(n_train) + ", val " +
                      std::to_string(n_val) + ", test " + std::to_string(counts.test) + ".\n";
  auto line = [&](const char* name, int from, int to, std::vector<std::string>& names) {
    split += std::string(name) + ":";
    for (int i = from; i < to; ++i) {
      split += " " + std::to_string(i);
      names.push_back(outputs[std::size_t(i)].scene["name"].get<std::string>());
    }
    split += "\n";
  };
  line("train", 0, n_train, sum.split_train);
  line("val", n_train, n_train + n_val, sum.split_val);
  line("test", n_train + n_val, scenes, sum.split_test);
  write_file_atomic(tmp / "splits.txt", split);
  const ojson info{{"generator", "motionlab data synth"}, {"profile", opt.profile}, {"seed", opt.seed},
                   {"scenes", scenes},                    {"version", opt.version}, {"duration_s", prof.duration_s},
                   {"azimuth_steps", prof.lidar.azimuth_steps}, {"azimuth_offset", prof.lidar.azimuth_offset},
                   {"max_range", prof.lidar.max_range},
                   {"ego_roof", prof.lidar.ego_roof},       {"no_return_points", prof.lidar.no_return_points}};
  write_file_atomic(tmp / "synth.json", info.dump(2) + "\n");

  staged.commit();
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return sum;
}

}  // namespace motionlab::data::synth

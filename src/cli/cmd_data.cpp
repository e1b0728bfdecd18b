// `motionlab data ground`: RANSAC ground segmentation of one sweep (more `data` commands come with the
// dataset reader and the synthetic generator).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "cli/cli.hpp"
#include "core/signals.hpp"
#include "cli/validators.hpp"
#include "core/fs.hpp"
#include "core/npy.hpp"
#include "core/resources.hpp"
#include "core/threads.hpp"
#include "config/experiment.hpp"
#include "core/strings.hpp"
#include "data/nuscenes/check.hpp"
#include "data/prepare.hpp"
#include "data/pointcloud.hpp"
#include "data/synth/synth.hpp"
#include "data/waymo/segment.hpp"
#include "geometry/ground.hpp"
#include "cli/schema_flags.hpp"

namespace motionlab::cli {

struct DataGroundOptions {
  std::string points, out, metrics;
  geometry::GroundOptions ground;  // the data.ground keys as flags, checked by their own rules (so --distance nan is refused)
  int threads = 0, fields = 0;
};

// IoU, precision and recall of a ground mask against per-point 0/1 labels, on all points and in a box.
void print_ground_metrics(const DataGroundOptions& opt, const data::PointCloud& cloud, const std::vector<std::uint8_t>& mask) {
  const NpyArray labels = read_npy(opt.metrics);
  if (labels.shape.size() != 1 || labels.shape[0] != std::int64_t(cloud.size()))
    throw InputError(opt.metrics + ": shape " + shape_string(labels.shape) + ", expected " + shape_string({std::int64_t(cloud.size())}) +
                     " (one 0/1 label per point of " + opt.points + ")");
  if (labels.dtype != DType::kUInt8 && labels.dtype != DType::kBool)
    throw InputError(opt.metrics + ": labels are " + dtype_name(labels.dtype) + ", expected uint8 or bool (1 = ground)");
  const auto& o = opt.ground;
  for (int region = 0; region < 2; ++region) {
    std::int64_t tp = 0, fp = 0, fn = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const float x = cloud.xyz[3 * i], y = cloud.xyz[3 * i + 1];
      if (region == 1 && !(x > o.x_range[0] && x < o.x_range[1] && y > o.y_range[0] && y < o.y_range[1])) continue;
      const bool g = labels.data[i] != 0, m = mask[i] != 0;
      tp += g && m, fp += !g && m, fn += g && !m;
    }
    const auto ratio = [](std::int64_t a, std::int64_t b) { return b > 0 ? double(a) / double(b) : 0.0; };
    std::printf("%s: IoU %.4f, precision %.4f, recall %.4f (%lld labelled ground)\n",
                region == 0 ? "all points" : "inside the fit box (x, y)", ratio(tp, tp + fp + fn), ratio(tp, tp + fp),
                ratio(tp, tp + fn), (long long)(tp + fn));
  }
}

int run_data_ground(DataGroundOptions opt) {
  if (!geometry::ground_segmenters().contains(opt.ground.method))
    throw InputError("--method: unknown ground segmenter '" + opt.ground.method + "' (one of: " +
                     join(geometry::ground_segmenters().names(), ", ") + ")");
  check_flags(opt.ground, "data.ground");  // the flags are the data.ground keys: the same rules as in a config
  check_output_file(opt.out, "--out");
  const data::PointCloud cloud =
      data::read_pcd_bin(opt.points, opt.fields > 0 ? opt.fields : data::point_fields_of(opt.points));
  const auto r =
      geometry::segment(cloud.xyz.data(), cloud.size(), opt.ground, ThreadBudget::resolve(opt.threads).total);
  if (!opt.metrics.empty()) print_ground_metrics(opt, cloud, r.mask);  // before writing: a bad label file writes nothing
  NpyArray mask = NpyArray::zeros(DType::kUInt8, {std::int64_t(cloud.size())});
  std::copy(r.mask.begin(), r.mask.end(), mask.data.begin());
  write_npy(opt.out, mask);
  char plane[160];
  std::snprintf(plane, sizeof plane, "%.4f x + %.4f y + %.4f z + %.4f = 0", r.plane[0], r.plane[1], r.plane[2],
                r.plane[3]);
  std::cout << opt.points << ": " << cloud.size() << " points, " << r.candidates << " candidates (z < "
            << opt.ground.candidate_max_z << " m)\n";
  if (r.found) {
    std::cout << "plane: " << plane << " (tilt " << std::acos(r.plane[2]) * 180.0 / M_PI << " deg, height "
              << r.plane[3] << " m below the sensor), " << r.inliers << " candidate inliers\n";
  } else {
    std::cout << "no near-horizontal plane found: every point is non-ground\n";
  }
  std::cout << "ground: " << r.ground << " points (" << 100.0 * double(r.ground) / double(cloud.size())
            << "%) -> " << opt.out << "\n";
  return 0;
}

int run_data_synth(const data::synth::SynthOptions& opt) {
  install_stop_handlers();  // SIGTERM / SIGINT: stop at the next safe point (docs/reliability.md, Signals)
  const auto s = data::synth::generate_dataset(opt);
  if (opt.format == "waymo") {
    std::printf("%s: %d Waymo segments, %d frames, %d labels, %.0f points per frame, %.1f MB, %.1f s (%.1f frames/s)\n",
                opt.out.string().c_str(), s.scenes, s.sweeps, s.annotations, double(s.points) / std::max(1, s.sweeps),
                double(s.bytes) / 1e6, s.seconds, s.sweeps / std::max(1e-9, s.seconds));
  } else {
    std::printf("%s: %d scenes, %d sweeps (%d keyframes), %d boxes, %.0f points per sweep, %.1f MB, %.1f s (%.1f sweeps/s)\n",
                opt.out.string().c_str(), s.scenes, s.sweeps, s.keyframes, s.annotations,
                double(s.points) / std::max(1, s.sweeps), double(s.bytes) / 1e6, s.seconds, s.sweeps / std::max(1e-9, s.seconds));
  }
  std::printf("splits: train %zu, val %zu, test %zu scenes (splits.txt)\n", s.split_train.size(), s.split_val.size(),
              s.split_test.size());
  return 0;
}

struct DataCheckOptions {
  data::nuscenes::CheckOptions check;
  std::string version;
};

// A Waymo folder: training/ or validation/ holding .tfrecord segments (or segments directly under it).
bool is_waymo_folder(const std::filesystem::path& root) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const char* sub : {"", "training", "validation"}) {
    if (!fs::is_directory(root / sub, ec)) continue;
    for (const auto& e : fs::directory_iterator(root / sub, ec))
      if (e.path().extension() == ".tfrecord") return true;
  }
  return false;
}

int run_data_check_waymo(const DataCheckOptions& o) {
  const auto rep = data::waymo::check_waymo_folder(o.check.root, ThreadBudget::resolve(o.check.threads).total);
  std::cout << rep.summary;
  if (rep.ok()) {
    std::cout << "ok: no problems found\n";
    return 0;
  }
  for (const auto& p : rep.problems) std::cout << "problem: " << p << "\n";
  if (rep.problem_count > rep.problems.size()) std::cout << "... and " << rep.problem_count - rep.problems.size() << " more\n";
  std::cerr << "error: " << o.check.root.string() << ": " << rep.problem_count << " problem(s), the first: " << rep.problems.front() << "\n";
  return 2;
}

int run_data_check(const DataCheckOptions& o) {
  if (is_waymo_folder(o.check.root)) return run_data_check_waymo(o);
  auto opt = o.check;
  opt.version = o.version;
  const auto rep = data::nuscenes::check_dataset(opt);
  std::cout << rep.summary;
  if (rep.ok()) {
    std::cout << "ok: no problems found\n";
    return 0;
  }
  // The problems are the check's report (stdout); stderr gets the one line of a failing command.
  for (const auto& p : rep.problems) std::cout << "problem: " << p << "\n";
  if (rep.problem_count > rep.problems.size()) {
    std::cout << "... and " << rep.problem_count - rep.problems.size() << " more\n";
  }
  std::cerr << "error: " << o.check.root.string() << ": " << rep.problem_count << " problem(s)"
            << (rep.problems.empty() ? "" : ", the first: " + rep.problems.front()) << "\n";
  return 2;
}

struct DataWaymoOptions {
  std::vector<std::string> files;
  bool points = false;
};

int run_data_waymo(const DataWaymoOptions& o) {
  for (const auto& f : o.files) std::cout << data::waymo::describe_segment(f, o.points);
  return 0;
}

struct DataPrepareOptions {
  std::string dataset, out, profile = "cpu", config, version, splits = "train,val,test";
  std::vector<std::string> overrides;
  int threads = 0;
};

int run_data_prepare(const DataPrepareOptions& o) {
  install_stop_handlers();  // SIGTERM / SIGINT: stop at the next safe point (docs/reliability.md, Signals)
  namespace fs = std::filesystem;
  const fs::path cfg = o.config.empty()
                           ? resource_dir() / "experiments/profiles" / (o.profile + ".yaml")
                           : fs::path(o.config);
  if (o.config.empty() && !profiles().contains(o.profile)) profiles().get(o.profile);  // the error lists the names
  const auto exp = config::resolve_experiment(cfg, o.overrides);
  data::PrepareOptions p;
  p.data = exp.config.data;
  if (!o.dataset.empty()) p.data.dataset = o.dataset;
  if (!o.version.empty()) p.data.version = o.version;
  p.dataset = p.data.dataset;
  p.version = p.data.version;
  p.out = o.out.empty() ? data::default_cache_dir(exp.config.runtime.cache_dir, p.data) : fs::path(o.out);
  p.splits = split(o.splits, ',');
  p.threads = o.threads;
  const auto s = data::prepare_cache(p);
  std::string per;
  for (const auto& [k, v] : s.per_split) per += (per.empty() ? "" : ", ") + k + " " + std::to_string(v);
  std::printf("%s: %zu samples (%s): %zu built, %zu kept; %.1f s (%.1f samples/s built)\ndata config hash: %s\n",
              p.out.string().c_str(), s.samples, per.c_str(), s.built, s.reused, s.seconds,
              double(s.built) / std::max(1e-9, s.seconds), s.hash.c_str());
  if (s.overlap_kept > 0) {
    std::printf("ground truth: %zu (cell, step) pairs valid because an earlier overlapping box moves points whose "
                "own box is missing there\n",
                s.overlap_kept);
  }
  return 0;
}

void add_data_command(CLI::App& app, Action& action) {
  auto* d = app.add_subcommand("data", "Datasets: synthetic generation, validation, ground segmentation");
  d->require_subcommand(1);
  {
    auto so = std::make_shared<data::synth::SynthOptions>();
    auto* s = d->add_subcommand("synth", "Generate a synthetic driving dataset (nuScenes layout, or Waymo v1 segments with --format waymo)");
    s->add_option("--out", so->out, "Output dataroot (created; must be empty unless --overwrite)")->required();
    s->add_option("--profile", so->profile, "Size profile: tiny, cpu, paper")->capture_default_str();
    s->add_option("--scenes", so->scenes, "Number of scenes (0 = the profile's)")->check(integer_in(0, 5000))->capture_default_str();
    s->add_option("--seed", so->seed, "Seed (same seed and options = identical bytes)")->check(integer_in(0, 9007199254740992.0))->capture_default_str();
    s->add_option("--version", so->version, "Table folder name")->capture_default_str();
    s->add_option("--threads", so->threads, "Threads (0 = the budget)")->capture_default_str()->check(integer_in(0, 4096));
    s->add_flag("--overwrite", so->overwrite, "Replace an existing non-empty output folder");
    s->add_option("--format", so->format, "nuscenes (v1.0 tables, .pcd.bin sweeps at 20 Hz) or waymo (v1 segments, 64-beam range images at 10 Hz)")
        ->capture_default_str();
    s->callback([&action, so] { action = [so] { return run_data_synth(*so); }; });
  }
  {
    auto po = std::make_shared<DataPrepareOptions>();
    auto* p = d->add_subcommand("prepare", "Build the sample cache (inputs, GT motion, weak frames) of a dataset");
    p->add_option("--dataset", po->dataset, "Dataroot (default: the config's data.dataset)");
    p->add_option("--out", po->out, "Cache folder (default: <runtime.cache_dir>/<dataset>-<data hash>)");
    p->add_option("--profile", po->profile, "Profile whose data settings to use (experiments/profiles)")->capture_default_str();
    p->add_option("--config", po->config, "Experiment config to take the data settings from (instead of --profile)");
    p->add_option("--version", po->version, "Table folder (default: the config's data.version)");
    p->add_option("--split", po->splits, "Splits to prepare, comma-separated")->capture_default_str();
    p->add_option("--threads", po->threads, "Threads (0 = the budget)")->capture_default_str()->check(integer_in(0, 4096));
    p->add_option("overrides", po->overrides, "key=value overrides of the config");
    p->callback([&action, po] { action = [po] { return run_data_prepare(*po); }; });
  }
  {
    auto co = std::make_shared<DataCheckOptions>();
    auto* c = d->add_subcommand("check", "Validate a dataroot (nuScenes format, or a Waymo v1 folder) and print its statistics");
    c->add_option("--dataset", co->check.root, "Dataroot (holds the version folder, samples/, sweeps/)")->required();
    c->add_option("--version", co->version, "Table folder (default: the only one under the dataroot)");
    c->add_option("--threads", co->check.threads, "Threads (0 = the budget)")->capture_default_str()->check(integer_in(0, 4096));
    c->add_option("--ground-keyframes", co->check.ground_keyframes,
                  "Keyframes the paper's RANSAC labels for the ground share (0 = skip)")
        ->capture_default_str()
        ->check(integer_in(0, 1000000));
    c->callback([&action, co] { action = [co] { return run_data_check(*co); }; });
  }
  auto o = std::make_shared<DataGroundOptions>();
  {
    auto wo = std::make_shared<DataWaymoOptions>();
    auto* w = d->add_subcommand("waymo", "Read Waymo Open Dataset v1 segments (.tfrecord) and describe each frame");
    w->add_option("files", wo->files, "segment-*.tfrecord files")->required();
    w->add_flag("--points", wo->points, "Decode the range images and count the points of each lidar");
    w->callback([wo, &action] { action = [wo] { return run_data_waymo(*wo); }; });
  }
  auto* g = d->add_subcommand("ground", "RANSAC ground of one sweep in its own sensor frame: uint8 per point, 1 = ground");
  g->add_option("--points", o->points, "A .pcd.bin sweep (x, y, z, intensity, ring float32)")->required();
  g->add_option("--out", o->out, "MASK.npy to write")->required();
  add_schema_flags(g, o->ground);  // every data.ground key: --method, --distance, --max-angle, --fit-x-range, ...
  g->add_option("--seed", o->ground.seed, "RNG seed")->check(integer_in(0, 9007199254740992.0))->capture_default_str();
  g->add_option("--fields", o->fields, "float32 per point: 5 (.pcd.bin) or 4 (KITTI .bin); default from the name")->check(integer_in(4, 5));
  g->add_option("--metrics", o->metrics, "LABELS.npy (uint8, 1 = ground per point): print IoU, precision, recall");
  g->add_option("--threads", o->threads, "Threads (0 = the budget)")->capture_default_str()->check(integer_in(0, 4096));
  g->callback([&action, o] { action = [o] { return run_data_ground(*o); }; });
}

}  // namespace motionlab::cli

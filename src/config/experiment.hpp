// The experiment config: every setting of one training + evaluation job, as typed structs. Its canonical
// form (sorted keys, defaults filled, runtime-only keys dropped) hashes to the run id.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "config/methods.hpp"
#include "config/models.hpp"
#include "core/config/schema.hpp"
#include "core/profiles.hpp"
#include "geometry/ground_options.hpp"
#include "config/loss_options.hpp"

namespace motionlab::config {

// BEV grid and frames (spec sections 1-2; defaults = the paper's nuScenes settings).
struct DataConfig {
  std::string dataset = "results/data/synth-cpu";  // nuScenes-format dataroot, or a Waymo v1 folder
  std::string format = "nuscenes";
  std::string version = "v1.0-synth";
  std::array<double, 2> x_range{-32.0, 32.0};
  std::array<double, 2> y_range{-32.0, 32.0};
  std::array<double, 2> z_range{-3.0, 2.0};
  std::array<double, 3> voxel_size{0.25, 0.25, 0.4};
  int num_frames = 5;       // input sweeps, oldest first
  int frame_stride = 4;     // sweeps between input frames (0.2 s at 20 Hz)
  int future_sweeps = 20;   // GT horizon (1 s)
  double annotation_ratio = 0.01;
  std::string annotation_mode = "per_frame";
  int fg_point_cap = 12000;
  int seg_point_cap = 30000;
  bool legacy_close_removal = false;
  std::int64_t annotation_seed = 0;
  geometry::GroundOptions ground;  // data.ground: the segmenter of `data prepare` (NG supervision); every key in the data hash

  template <class V>
  void visit(V& v) {
    v("dataset", dataset, Rule().doc("dataroot: nuScenes-format (tables, samples/, sweeps/) or Waymo v1 (training/, validation/ *.tfrecord)"));
    v("format", format, Rule().one_of({"nuscenes", "waymo"}).added_later(std::string("nuscenes"))
                            .doc("the dataset's format: nuscenes, or waymo (v1 segments, 10 Hz; docs/waymo.md)"));
    v("version", version, Rule().doc("table folder name, e.g. v1.0-trainval, v1.0-mini, v1.0-synth"));
    v("x_range", x_range, Rule().between(-1000, 1000).strictly_increasing().doc("BEV crop along x, metres (strict bounds)"));
    v("y_range", y_range, Rule().between(-1000, 1000).strictly_increasing().doc("BEV crop along y, metres (strict bounds)"));
    v("z_range", z_range, Rule().between(-1000, 1000).strictly_increasing().doc("height crop, metres (strict bounds)"));
    v("voxel_size", voxel_size, Rule().greater_than(0).at_most(10).doc("voxel edge lengths x, y, z in metres"));
    v("num_frames", num_frames, Rule().between(1, 20).doc("input sweeps per sample"));
    v("frame_stride", frame_stride, Rule().between(1, 20).doc("sweeps between input frames"));
    v("future_sweeps", future_sweeps, Rule().between(1, 40).doc("future sweeps of GT motion"));
    v("annotation_ratio", annotation_ratio,
      Rule().greater_than(0).at_most(1).doc("fraction of points with FG/BG labels (1 = full masks)"));
    v("annotation_mode", annotation_mode,
      Rule().one_of({"per_frame", "one_frame_per_sequence"})
          .doc("per_frame: every keyframe partially labelled; one_frame_per_sequence: one frame in 10"));
    v("fg_point_cap", fg_point_cap, Rule().between(1, 1000000).doc("max FG/NG points per frame in the losses"));
    v("seg_point_cap", seg_point_cap, Rule().between(1, 1000000).doc("max points in the FG/BG loss"));
    v("legacy_close_removal", legacy_close_removal,
      Rule().doc("remove close points of the +-0.5 s frames in the current frame, as the CVPR code"));
    v("annotation_seed", annotation_seed,
      Rule().between(0, 2147483647).doc("seed of the partial-annotation permutations (fixed across training seeds)"));
    v("ground", ground, Rule().added_later(nlohmann::json::object()).doc("ground segmentation of the keyframes"));
  }
};

struct ModelConfig {
  std::string name = "weakmotionnet";
  double width = 1.0;

  template <class V>
  void visit(V& v) {
    v("name", name, Rule().one_of(model_names()).doc("network (motionlab list model)"));
    v("width", width, Rule().greater_than(0).at_most(4).doc("channel width multiplier (1 = the paper's model)"));
  }
};

// The motion loss: `preset` names one of the paper's configurations (motionlab list loss) and supplies
// the defaults of the option keys (penalty.*, past_term, reweight, theta2, smooth_*, combination); keys set
// explicitly override it. The run id hashes the resolved options: a spelling whose options equal a preset's
// is that preset (so `preset: chamfer_gm` with `past_term: true` is `multiframe_gm`), any other is hashed
// by its options alone.
// The schedule (loss.phi, loss.conf_warmup_epochs, loss.penalty_warmup_epochs) is loss::LossSchedule's.
struct LossConfig {
  std::string preset = "rccd_smooth";
  double alpha_bg = 0.005;
  loss::LossSchedule schedule;
  loss::MotionLossOptions shape = loss::MotionLossOptions();  // the options a preset fixes; defaults = rccd_smooth's

  // The options the trainer uses: the shape with the schedule.
  loss::MotionLossOptions options() const {
    loss::MotionLossOptions o = shape;
    static_cast<loss::LossSchedule&>(o) = schedule;
    return o;
  }

  template <class V>
  void visit(V& v) {
    v("preset", preset, Rule().one_of(loss::loss_presets().names())
                            .doc("named loss configuration (motionlab list loss); defaults of the option keys"));
    v("alpha_bg", alpha_bg, Rule().at_least(0).at_most(1).doc("weight of BG points in the FG/BG cross-entropy"));
    schedule.visit_schedule(v, "phi");
    shape.visit_shape(v);
  }
};

struct TrainConfig {
  int epochs = 80;
  int batch_size = 16;
  double lr = 5e-4;
  std::vector<int> milestones{10, 20, 30, 40};
  double gamma = 0.5;
  double beta1 = 1.0;
  double beta2 = 5.0;
  int stage1_epochs = 40;      // PreSegNet (WeakMotion-FB with partial labels)
  int stage1_batch_size = 32;
  int samples_per_epoch = 0;         // 0 = every training sample each epoch
  int stage1_samples_per_epoch = 0;  // PreSegNet keyframes per epoch; 0 = all
  bool presegnet_bn_train_mode = false;
  std::string precision = "fp32";  // fp32 | bf16 (autocast of the convolutions in every forward pass)

  template <class V>
  void visit(V& v) {
    v("epochs", epochs, Rule().between(1, 10000).doc("training epochs"));
    v("batch_size", batch_size, Rule().between(1, 4096).doc("samples per batch"));
    v("lr", lr, Rule().greater_than(0).at_most(1).doc("Adam learning rate"));
    v("milestones", milestones, Rule().between(1, 100000).strictly_increasing().doc("epochs after which the LR decays"));
    v("gamma", gamma, Rule().greater_than(0).at_most(1).doc("LR decay factor at each milestone"));
    v("beta1", beta1, Rule().between(0, 1e6).doc("weight of the FG/BG classification loss"));
    v("beta2", beta2, Rule().between(0, 1e6).doc("weight of the motion loss"));
    v("stage1_epochs", stage1_epochs, Rule().between(1, 10000).doc("PreSegNet epochs (stage 1 of WeakMotion-FB)"));
    v("stage1_batch_size", stage1_batch_size, Rule().between(1, 4096).doc("PreSegNet batch size"));
    v("samples_per_epoch", samples_per_epoch,
      Rule().between(0, 1e9).doc("training samples drawn (without replacement) per epoch; 0 = the whole split"));
    v("stage1_samples_per_epoch", stage1_samples_per_epoch,
      Rule().between(0, 1e9).doc("labelled keyframes drawn per PreSegNet epoch; 0 = all"));
    v("presegnet_bn_train_mode", presegnet_bn_train_mode,
      Rule().doc("predict the stage-2 FG masks with BatchNorm in train mode (the reference quirk)"));
    v("precision", precision,
      Rule().one_of({"fp32", "bf16"}).added_later("fp32")
          .doc("fp32, or bf16: the convolutions autocast to bfloat16 in training and evaluation (losses, "
               "BatchNorm statistics and the optimizer stay fp32); ~1.45x faster training steps on AVX512-BF16"));
  }
};

// Settings that change how a job runs, never what it computes: not hashed.
struct RuntimeConfig {
  int threads = 0;
  std::string runs_dir = "results/runs";
  std::string log_level = "info";
  std::string cache_dir = "results/cache";
  std::string device = "auto";
  std::string cpu_isa = "auto";
  bool reuse_presegnet = true;

  template <class V>
  void visit(V& v) {
    v("threads", threads, Rule().between(0, 1024).doc("intra-op threads (0 = all cores)"));
    v("reuse_presegnet", reuse_presegnet,
      Rule().doc("take PreSegNet (stage 1) from an earlier run whose stage 1 is the same computation (same "
                 "data, seed, stage-1 keys, build, threads and device; under cache_dir/stage1) instead of "
                 "training it again"));
    v("device", device, Rule().doc("where training and evaluation run: auto (a GPU when LibTorch has one, else the "
                                   "CPU), cpu, cuda or cuda:N"));
    v("cpu_isa", cpu_isa,
      Rule()
          .one_of({"auto", "sse41", "avx", "avx2", "avx512_core", "avx512_core_vnni", "avx512_core_bf16", "avx512_core_amx"})
          .doc("the highest instruction set oneDNN and ATen may use (auto: the CPU's best): the same level on two CPU "
               "kinds makes their runs compute alike; recorded in the provenance's cpu.kind"));
    v("runs_dir", runs_dir, Rule().doc("where run folders are created"));
    v("log_level", log_level, Rule().one_of({"trace", "debug", "info", "warn", "error"}).doc("log verbosity"));
    v("cache_dir", cache_dir, Rule().doc("where sample caches live (one folder per dataset and data config)"));
  }
};

// The evaluation protocol's bounds that differ between datasets (the rest is fixed: eval/metrics.hpp).
struct EvalConfig {
  double static_threshold = 0.01;
  double fast_to = 20.0;

  template <class V>
  void visit(V& v) {
    v("static_threshold", static_threshold,
      Rule().greater_than(0).at_most(1).added_later(0.01)
          .doc("a cell is static when its GT motion stays within this at every future sweep, m (nuScenes 0.01 "
               "= 0.2 m / 20 sweeps; the waymo profiles 0.02 = 0.2 m / 10 frames, UNCERTAIN: docs/reference.md)"));
    v("fast_to", fast_to, Rule().greater_than(5).at_most(1000).added_later(20.0)
                              .doc("the fast group is [5, fast_to) m over 1 s (nuScenes 20, Waymo 40)"));
  }
};

struct ExperimentConfig {
  std::string method = "weakmotion_fb";
  std::string profile = "paper";
  std::int64_t seed = 0;
  DataConfig data;
  ModelConfig model;
  LossConfig loss;
  TrainConfig train;
  EvalConfig eval;
  RuntimeConfig runtime;

  template <class V>
  void visit(V& v) {
    v("method", method,
      Rule()
          .one_of(method_catalog().names())
          .doc("training method (motionlab list method)"));
    v("profile", profile, Rule().one_of(profiles().names()).doc("size profile the config was written for"));
    v("seed", seed, Rule().between(0, 2147483647).doc("global seed (the run id changes with it, the group id does not)"));
    v("data", data);
    v("model", model);
    v("loss", loss);
    v("train", train);
    v("eval", eval, Rule().added_later(nlohmann::json::object()).doc("evaluation protocol bounds"));
    v("runtime", runtime, Rule().runtime_only());
  }
};

// A config read from a file with overrides applied, plus its identity.
struct ResolvedExperiment {
  ExperimentConfig config;
  nlohmann::json canonical;  // hashed form
  nlohmann::json full;       // including runtime-only keys
  std::string run_id;        // sha256 of the canonical JSON
  std::string group_id;      // sha256 of the canonical JSON without the seed
  std::vector<std::string> unread;  // keys the method never reads, left out of the canonical form
};

// Whether a method trains the PreSegNet stage (and so reads train.stage1_* and presegnet_bn_train_mode).
// The trainer's method registry must agree (a torch test checks it).
bool method_has_presegnet_stage(const std::string& method);

ResolvedExperiment resolve_experiment(const std::filesystem::path& file, const std::vector<std::string>& overrides);

// Identity of an already-bound config (used after programmatic changes, e.g. by sweeps).
ResolvedExperiment identify(const ExperimentConfig& config);

// Renders JSON as block YAML with sorted keys (valid YAML that reads back to the same config).
std::string to_yaml(const nlohmann::json& j);

}  // namespace motionlab::config

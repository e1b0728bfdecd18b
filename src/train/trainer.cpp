#include "train/trainer.hpp"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <chrono>
#include <ctime>
#include <csignal>
#include <optional>
#include <fstream>
#include <future>
#include <random>
#include <set>
#include <thread>
#include <unistd.h>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/npy.hpp"
#include "core/progress.hpp"
#include "core/provenance.hpp"
#include "core/threads.hpp"
#include "data/bev.hpp"
#include "data/cache.hpp"
#include "data/labels.hpp"
#include "data/prepare.hpp"
#include "eval/figure.hpp"
#include "eval/metrics.hpp"
#include "loss/motion_loss.hpp"
#include "loss/registries.hpp"
#include "loss/seg_loss.hpp"
#include "model/checkpoint.hpp"
#include "model/networks.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::train {

const Registry<Method>& methods() {
  static const Registry<Method>* reg = [] {
    auto* r = new Registry<Method>("method");
    r->add("weakmotion_fb", "WeakMotion-FB: PreSegNet FG masks (GT masks at 100%) supervise RCCD; FG/BG head",
           {"weakmotion_fb", "weakmotionnet", PointSet::kForeground, true, true, ""});
    r->add("weakmotion_ng", "WeakMotion-NG: RANSAC non-ground points supervise motion; seg head from one frame in 10",
           {"weakmotion_ng", "weakmotionnet", PointSet::kNonGround, true, false, ""});
    r->add("selfmotion_ng", "SelfMotion-NG: non-ground points, no labels, no seg head",
           {"selfmotion_ng", "selfmotionnet", PointSet::kNonGround, false, false, ""});
    r->add("raw_points", "every point supervises motion (Tables 7 and 9; seg head when the model has one)",
           {"raw_points", "", PointSet::kRaw, true, false, ""});
    r->add("weakmotion_cvpr", "the CVPR'23 WeakMotion: PreSegNet FG masks and the public CCD (use loss.preset=ccd_cvpr)",
           {"weakmotion_cvpr", "weakmotionnet", PointSet::kForeground, true, true, ""});
    register_listing("method", [r] { return r->listing(); });
    return r;
  }();
  return *reg;
}

namespace {

constexpr int kPrev = 0, kCur = 1, kNext = 2;
const char* const kFrameKeys[3] = {"prev", "cur", "next"};

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
std::uint64_t str_hash(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

struct Frame {
  bool present = false, labelled = false, ground_found = false;
  std::string token;
  std::int64_t n_raw = 0;
  std::vector<float> xyz;
  std::vector<std::uint8_t> fgbg, ground;
  std::vector<std::uint32_t> rank;
  std::size_t size() const { return fgbg.size(); }
};

struct Sample {
  data::CacheEntry entry;
  torch::Tensor bev;  // (T, H, W, C)
  Frame frames[3];
  std::vector<std::int16_t> cells;  // (P, 2)
  // Dense GT (evaluation only)
  std::vector<float> gt_disp, valid, cat, non_empty;
  int steps = 0;
};

struct Context {
  config::ExperimentConfig cfg;
  Method method;
  data::BevGrid grid;
  std::string hash;
  data::CacheIndex cache;
  int threads = 1;
  std::set<std::string> annotated;  // keyframe tokens carrying partial labels (all of them in per_frame mode)
  std::map<std::string, double> omega;  // sample name -> omega (one_frame_per_sequence)
  std::map<std::string, std::array<std::vector<std::uint8_t>, 3>> predicted_fg;  // PreSegNet masks
};

// One forward pass in the run's precision (train.precision; outputs fp32).
model::NetOutput forward(const Context& c, model::NetworkImpl& net, const torch::Tensor& x) {
  return model::forward_in_precision(net, x, c.cfg.train.precision == "bf16");
}

Sample load_sample(const Context& c, const data::CacheEntry& e, bool with_gt) {
  const auto f = data::CacheFile::open(e.file, c.hash, true);
  Sample s;
  s.entry = e;
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y(), C = c.grid.size_z();
  const auto vox = f.view<std::uint16_t>("voxels");
  const auto counts = f.view<std::int32_t>("voxel_counts");
  const std::int64_t T = counts.shape[0];
  s.bev = torch::zeros({T, H, W, C}, torch::kFloat32);
  float* b = s.bev.data_ptr<float>();
  std::size_t v = 0;
  for (std::int64_t t = 0; t < T; ++t)
    for (std::int32_t k = 0; k < counts[std::size_t(t)]; ++k, ++v) {
      const std::int64_t i = vox[3 * v], j = vox[3 * v + 1], z = vox[3 * v + 2];
      b[((t * H + i) * W + j) * C + z] = 1.0f;
    }
  for (int k = 0; k < 3; ++k) {
    Frame& fr = s.frames[k];
    const auto& m = f.meta()["frames"][kFrameKeys[k]];
    fr.present = m.value("present", false);
    if (!fr.present) continue;
    fr.labelled = m.value("labelled", false);
    fr.ground_found = m.value("ground_found", false);
    fr.token = m.value("token", "");
    fr.n_raw = m.value("n_raw", std::int64_t(0));
    const std::string key = kFrameKeys[k];
    const auto xyz = f.view<float>(key + "_xyz");
    fr.xyz.assign(xyz.data, xyz.data + xyz.size());
    const auto lab = f.view<std::uint8_t>(key + "_fgbg");
    fr.fgbg.assign(lab.data, lab.data + lab.size());
    const auto g = f.view<std::uint8_t>(key + "_ground");
    fr.ground.assign(g.data, g.data + g.size());
    const auto r = f.view<std::uint32_t>(key + "_rank");
    fr.rank.assign(r.data, r.data + r.size());
  }
  const auto cells = f.view<std::int16_t>("gt_cells");
  s.cells.assign(cells.data, cells.data + cells.size());
  if (with_gt) {
    const auto disp = f.view<float>("gt_disp");
    const auto valid = f.view<std::uint8_t>("gt_valid");
    const auto cat = f.view<float>("gt_cat");
    const std::size_t P = std::size_t(cells.shape[0]), HW = std::size_t(H * W);
    s.steps = int(disp.shape[0]);
    s.gt_disp.assign(std::size_t(s.steps) * HW * 2, 0.0f);
    s.valid.assign(std::size_t(s.steps) * HW, 0.0f);
    s.cat.assign(HW * 5, 0.0f);
    s.non_empty.assign(HW, 0.0f);
    for (std::size_t p = 0; p < P; ++p) {
      const std::size_t cell = std::size_t(cells[2 * p]) * std::size_t(W) + std::size_t(cells[2 * p + 1]);
      s.non_empty[cell] = 1.0f;
      for (int q = 0; q < 5; ++q) s.cat[cell * 5 + std::size_t(q)] = cat[p * 5 + std::size_t(q)];
      for (int st = 0; st < s.steps; ++st) {
        s.gt_disp[(std::size_t(st) * HW + cell) * 2] = disp[(std::size_t(st) * P + p) * 2];
        s.gt_disp[(std::size_t(st) * HW + cell) * 2 + 1] = disp[(std::size_t(st) * P + p) * 2 + 1];
        s.valid[std::size_t(st) * HW + cell] = float(valid[std::size_t(st) * P + p]);
      }
    }
  }
  return s;
}

// Label code of point i of a frame under the partial annotation: 1 BG, 2 FG, 3 unannotated.
std::uint8_t partial_label(const Context& c, const Frame& f, std::size_t i) {
  if (!f.labelled || f.fgbg[i] == 0 || !c.annotated.count(f.token)) return data::kUnannotated;
  const std::size_t k = data::annotated_count(std::size_t(f.n_raw), c.cfg.data.annotation_ratio);
  return f.rank[i] < k ? f.fgbg[i] : data::kUnannotated;
}

torch::Tensor points_tensor(const Frame& f, const std::vector<std::uint32_t>& idx) {
  auto t = torch::empty({std::int64_t(idx.size()), 3}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (std::size_t k = 0; k < idx.size(); ++k) std::copy_n(&f.xyz[3 * idx[k]], 3, p + 3 * k);
  return t;
}

std::vector<std::uint32_t> cap_indices(std::vector<std::uint32_t> idx, int cap, std::uint64_t seed) {
  if (int(idx.size()) <= cap) return idx;
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < std::size_t(cap); ++i) {
    std::uniform_int_distribution<std::size_t> d(i, idx.size() - 1);
    std::swap(idx[i], idx[d(rng)]);
  }
  idx.resize(std::size_t(cap));
  std::sort(idx.begin(), idx.end());
  return idx;
}

// The supervision mask of frame k of a sample: FG (GT or predicted), non-ground, or every point.
std::vector<std::uint8_t> motion_mask(const Context& c, const Sample& s, int k) {
  const Frame& f = s.frames[k];
  std::vector<std::uint8_t> m(f.size(), 0);
  switch (c.method.points) {
    case PointSet::kRaw: std::fill(m.begin(), m.end(), 1); break;
    case PointSet::kNonGround:
      for (std::size_t i = 0; i < f.size(); ++i) m[i] = f.ground[i] ? 0 : 1;
      break;
    case PointSet::kForeground: {
      auto it = c.predicted_fg.find(s.entry.name);
      if (it != c.predicted_fg.end()) return it->second[std::size_t(k)];
      for (std::size_t i = 0; i < f.size(); ++i) m[i] = f.fgbg[i] == data::kFg;
      break;
    }
  }
  return m;
}

struct Batch {
  torch::Tensor bev;  // (B, T, H, W, C)
  std::vector<loss::MotionLossSample> motion;
  std::vector<loss::SegLossSample> seg;
  double load_s = 0;
};

Batch make_batch(const Context& c, const std::vector<data::CacheEntry>& entries, int epoch) {
  const auto t0 = std::chrono::steady_clock::now();
  Batch b;
  std::vector<torch::Tensor> bevs;
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y();
  for (const auto& e : entries) {
    const Sample s = load_sample(c, e, false);
    bevs.push_back(s.bev);
    const std::uint64_t seed = mix(mix(std::uint64_t(c.cfg.seed), std::uint64_t(epoch)), str_hash(e.name));
    loss::MotionLossSample ms;
    torch::Tensor sets[3];
    for (int k = 0; k < 3; ++k) {
      const auto m = motion_mask(c, s, k);
      std::vector<std::uint32_t> idx;
      for (std::size_t i = 0; i < m.size(); ++i)
        if (m[i]) idx.push_back(std::uint32_t(i));
      if (k == kCur) ms.current_all = points_tensor(s.frames[k], idx);
      sets[k] = points_tensor(s.frames[k], cap_indices(idx, c.cfg.data.fg_point_cap, mix(seed, std::uint64_t(k))));
    }
    ms.past = sets[kPrev], ms.current = sets[kCur], ms.future = sets[kNext];
    // Static term: BG points (FB) or ground points (NG) of the current frame; none for raw points.
    if (c.method.points != PointSet::kRaw) {
      const Frame& f = s.frames[kCur];
      const auto m = motion_mask(c, s, kCur);
      std::vector<std::uint32_t> idx;
      for (std::size_t i = 0; i < f.size(); ++i) {
        const bool stat = c.method.points == PointSet::kNonGround ? (f.ground[i] != 0 && f.ground_found) : m[i] == 0;
        if (stat) idx.push_back(std::uint32_t(i));
      }
      ms.static_points = points_tensor(f, idx);
    }
    auto ne = torch::zeros({H, W}, torch::kFloat32);
    float* nep = ne.data_ptr<float>();
    for (std::size_t p = 0; p + 1 < s.cells.size(); p += 2) nep[std::int64_t(s.cells[p]) * W + s.cells[p + 1]] = 1.0f;
    ms.non_empty = ne;
    b.motion.push_back(std::move(ms));
    if (c.method.seg_loss) {
      const Frame& f = s.frames[kCur];
      std::vector<std::uint32_t> idx(f.size());
      std::iota(idx.begin(), idx.end(), 0u);
      idx = cap_indices(idx, c.cfg.data.seg_point_cap, mix(seed, 99));
      loss::SegLossSample ss;
      ss.points = points_tensor(f, idx);
      ss.labels = torch::empty({std::int64_t(idx.size())}, torch::kUInt8);
      auto* lp = ss.labels.data_ptr<std::uint8_t>();
      for (std::size_t q = 0; q < idx.size(); ++q) lp[q] = partial_label(c, f, idx[q]);
      auto it = c.omega.find(e.name);
      ss.weight = it == c.omega.end() ? 1.0 : it->second;
      b.seg.push_back(std::move(ss));
    }
  }
  b.bev = torch::stack(bevs);
  b.load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return b;
}

void set_lr(torch::optim::Adam& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

double lr_at(const config::TrainConfig& t, int epoch) {  // epoch 1-based; decays after each milestone epoch
  double lr = t.lr;
  for (int m : t.milestones)
    if (epoch > m) lr *= t.gamma;
  return lr;
}

void append_line(const fs::path& p, const json& j) {
  std::ofstream f(p, std::ios::app);
  f << j.dump() << "\n";
  f.flush();
}

void write_status(const fs::path& dir, const json& status) { write_file_atomic(dir / "status.json", status.dump(2) + "\n"); }

model::ModelOptions model_options(const Context& c, bool single_frame) {
  model::ModelOptions o;
  o.frames = single_frame ? 1 : c.cfg.data.num_frames;
  o.height_channels = int(c.grid.size_z());
  o.width = c.cfg.model.width;
  o.grid_h = int(c.grid.size_x());
  o.grid_w = int(c.grid.size_y());
  return o;
}

struct StageTimes {
  double data = 0, forward = 0, loss = 0, backward = 0, step = 0;
  json to_json() const {
    return {{"data_wait_s", data}, {"forward_s", forward}, {"loss_s", loss}, {"backward_s", backward}, {"optimizer_s", step}};
  }
};

// One training stage (PreSegNet or the motion network) with checkpoints and resume.
// Returns false when the loss diverged.
struct StageSpec {
  std::string name;  // "presegnet" | "motion"
  int epochs, batch_size;
  int per_epoch = 0;  // items drawn per epoch (a fresh subset each epoch); 0 = all
  std::function<Batch(const std::vector<data::CacheEntry>&, int)> make;
  std::function<torch::Tensor(model::NetworkImpl&, Batch&, int, std::map<std::string, double>&, StageTimes&)> step;
  std::vector<data::CacheEntry> items;
  // Model selection (spec Q23): a validation score computed after each of the last `select_last` epochs;
  // the best epoch's weights (<stage>_best.pt) end the stage instead of the last ones.
  std::function<double(model::NetworkImpl&)> select;
  int select_last = 0;
};

// Copies the weights (parameters and buffers) of `from` into `to`.
void copy_weights(model::NetworkImpl& from, model::NetworkImpl& to) {
  torch::NoGradGuard ng;
  auto src = model::state_dict(from);
  auto dst = model::state_dict(to);
  for (std::size_t i = 0; i < dst.size(); ++i) dst[i].second.copy_(src[i].second);
}

bool run_stage(const Context& c, model::Network net, const StageSpec& st, const fs::path& dir, bool progress,
               json* summary) {
  const fs::path ckpt = dir / "checkpoints" / (st.name + "_last.pt");
  fs::create_directories(dir / "checkpoints");
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(c.cfg.train.lr).betas({0.9, 0.999}).eps(1e-8));
  int start = 1;
  const fs::path best_ckpt = dir / "checkpoints" / (st.name + "_best.pt");
  double best_score = -1;
  int best_epoch = 0;
  if (fs::exists(ckpt)) {
    auto loaded = model::load_checkpoint(ckpt, net->name());
    copy_weights(*loaded.net, *net);
    model::load_optimizer_state(ckpt, opt);
    start = loaded.meta.value("epoch", 0) + 1;
    spdlog::info("{}: resuming {} from epoch {}", dir.string(), st.name, start);
    if (st.select && fs::exists(best_ckpt)) {
      const auto best = model::load_checkpoint(best_ckpt, net->name());
      best_score = best.meta.value("select_score", -1.0);
      best_epoch = best.meta.value("epoch", 0);
    }
  }
  const fs::path log = dir / "train.jsonl";
  // Epochs logged by a killed attempt after its last checkpoint are redone: drop their lines.
  if (fs::exists(log)) {
    std::ifstream in(log);
    std::string kept, line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      try {
        const json j = json::parse(line);
        if (j.value("stage", "") == st.name && j.value("epoch", 0) >= start) continue;
      } catch (const json::exception&) {
        continue;  // a line cut by the kill
      }
      kept += line + "\n";
    }
    write_file_atomic(log, kept);
  }
  // Crash injection for the resume tests: MOTIONLAB_TEST_KILL_AT=<stage>:<epoch>:<batch> sends SIGKILL there.
  std::optional<std::pair<int, int>> kill_at;
  if (const char* k = std::getenv("MOTIONLAB_TEST_KILL_AT")) {
    const std::string spec = k;
    const auto a = spec.find(':'), b = spec.rfind(':');
    if (a != std::string::npos && b > a && spec.substr(0, a) == st.name) {
      kill_at = std::make_pair(std::stoi(spec.substr(a + 1, b - a - 1)), std::stoi(spec.substr(b + 1)));
    }
  }
  StageTimes total;
  std::size_t total_samples = 0;
  double total_s = 0;
  for (int epoch = start; epoch <= st.epochs; ++epoch) {
    const double lr = lr_at(c.cfg.train, epoch);
    set_lr(opt, lr);
    net->train();
    // The order of the epoch is a function of (seed, epoch): a resumed run sees the same batches.
    std::vector<std::size_t> order(st.items.size());
    std::iota(order.begin(), order.end(), 0);
    std::mt19937_64 rng(mix(std::uint64_t(c.cfg.seed), std::uint64_t(epoch) + (st.name == "presegnet" ? 1000000 : 0)));
    std::shuffle(order.begin(), order.end(), rng);
    if (st.per_epoch > 0 && std::size_t(st.per_epoch) < order.size()) order.resize(std::size_t(st.per_epoch));
    std::vector<std::vector<data::CacheEntry>> batches;
    for (std::size_t i = 0; i < order.size(); i += std::size_t(st.batch_size)) {
      std::vector<data::CacheEntry> b;
      for (std::size_t j = i; j < std::min(order.size(), i + std::size_t(st.batch_size)); ++j) b.push_back(st.items[order[j]]);
      batches.push_back(std::move(b));
    }
    std::unique_ptr<Progress> bar;
    if (progress) {
      ProgressOptions po;
      po.unit = "batches";
      bar = std::make_unique<Progress>(st.name + " epoch " + std::to_string(epoch) + "/" + std::to_string(st.epochs),
                                       std::int64_t(batches.size()), po);
    }
    StageTimes times;
    std::map<std::string, double> sums;
    double loss_sum = 0;
    int counted = 0;
    const auto e0 = std::chrono::steady_clock::now();
    // Prefetch: the next batch is assembled on a worker while this one trains.
    std::future<Batch> next = std::async(std::launch::async, st.make, batches[0], epoch);
    for (std::size_t bi = 0; bi < batches.size(); ++bi) {
      const auto w0 = std::chrono::steady_clock::now();
      Batch batch = next.get();
      times.data += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      if (bi + 1 < batches.size()) next = std::async(std::launch::async, st.make, batches[bi + 1], epoch);
      std::map<std::string, double> terms;
      opt.zero_grad();
      torch::Tensor loss = st.step(*net, batch, epoch, terms, times);
      const double value = loss.item<double>();
      if (!std::isfinite(value)) {
        if (bi + 1 < batches.size()) next.wait();
        write_status(dir, {{"state", "diverged"}, {"data_hash", c.hash}, {"stage", st.name}, {"epoch", epoch}, {"batch", bi},
                           {"reason", "non-finite loss (" + std::to_string(value) + ")"}});
        spdlog::error("{}: {} loss is not finite at epoch {} batch {}: run diverged", dir.string(), st.name, epoch, bi);
        return false;
      }
      if (kill_at && kill_at->first == epoch && kill_at->second == int(bi)) {
        spdlog::warn("MOTIONLAB_TEST_KILL_AT: killing the process at epoch {} batch {}", epoch, bi);
        std::raise(SIGKILL);
      }
      const auto b0 = std::chrono::steady_clock::now();
      if (loss.requires_grad()) loss.backward();
      const auto b1 = std::chrono::steady_clock::now();
      opt.step();
      const auto b2 = std::chrono::steady_clock::now();
      times.backward += std::chrono::duration<double>(b1 - b0).count();
      times.step += std::chrono::duration<double>(b2 - b1).count();
      loss_sum += value;
      ++counted;
      for (const auto& [k, v] : terms) sums[k] += v;
      if (bar) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "loss %.4f lr %.2g", loss_sum / counted, lr);
        bar->set_status(buf);
        bar->advance();
      }
    }
    if (bar) bar->finish();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
    json terms = json::object();
    for (const auto& [k, v] : sums) terms[k] = v / std::max(1, counted);
    json line = {{"stage", st.name}, {"epoch", epoch}, {"lr", lr}, {"loss", loss_sum / std::max(1, counted)},
                 {"terms", terms}, {"items", order.size()}, {"seconds", secs}, {"samples_per_s", double(order.size()) / secs},
                 {"times", times.to_json()}};
    if (st.select && epoch > st.epochs - st.select_last) {
      const double score = st.select(*net);
      line["select_score"] = score;
      if (score > best_score) {
        best_score = score, best_epoch = epoch;
        model::save_checkpoint(best_ckpt, *net, {{"epoch", epoch}, {"stage", st.name}, {"select_score", score}});
      }
    }
    append_line(log, line);
    total.data += times.data, total.forward += times.forward, total.loss += times.loss, total.backward += times.backward,
        total.step += times.step;
    total_samples += order.size();
    total_s += secs;
    model::save_checkpoint(ckpt, *net, {{"epoch", epoch}, {"stage", st.name}}, &opt);
  }
  if (st.select && fs::exists(best_ckpt)) {
    const auto best = model::load_checkpoint(best_ckpt, net->name());
    copy_weights(*best.net, *net);
    spdlog::info("{}: {} ends with epoch {} (best validation score {:.4f})", dir.string(), st.name, best_epoch, best_score);
  }
  if (summary) {
    (*summary)[st.name] = {{"epochs", st.epochs}, {"items", st.items.size()}, {"items_per_epoch", total_samples / std::size_t(std::max(1, st.epochs - start + 1))},
                           {"samples_per_s", total_s > 0 ? double(total_samples) / total_s : 0.0},
                           {"seconds", total_s}, {"times", total.to_json()}};
  }
  return true;
}

// FG/BG of every in-range point of the three keyframes of every training sample, by PreSegNet in eval
// mode (or train mode, the reference quirk) on each frame's own BEV in the current frame's coordinates.
void predict_fg_masks(Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& items) {
  const bool bn_train = c.cfg.train.presegnet_bn_train_mode;
  if (bn_train) net.train();
  else net.eval();
  torch::NoGradGuard ng;
  if (items.empty()) return;
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y(), C = c.grid.size_z();
  struct Loaded {
    Sample s;
    std::vector<int> frames;  // present, non-empty keyframes
    torch::Tensor bev;        // (frames, 1, H, W, C)
  };
  // Loading and voxelising the next sample overlaps the forward pass of this one.
  auto load = [&c, H, W, C](const data::CacheEntry& e) {
    Loaded l{load_sample(c, e, false), {}, {}};
    std::vector<torch::Tensor> bevs;
    for (int k = 0; k < 3; ++k) {
      const Frame& f = l.s.frames[k];
      if (!f.present || f.size() == 0) continue;
      const auto occ = data::voxelize(f.xyz.data(), f.size(), c.grid);
      auto bev = torch::empty({1, H, W, C}, torch::kFloat32);
      float* p = bev.data_ptr<float>();
      for (std::size_t i = 0; i < occ.size(); ++i) p[i] = float(occ[i]);
      bevs.push_back(bev);
      l.frames.push_back(k);
    }
    if (!bevs.empty()) l.bev = torch::stack(bevs);
    return l;
  };
  std::future<Loaded> next = std::async(std::launch::async, load, items[0]);
  for (std::size_t n = 0; n < items.size(); ++n) {
    Loaded l = next.get();
    if (n + 1 < items.size()) next = std::async(std::launch::async, load, items[n + 1]);
    std::array<std::vector<std::uint8_t>, 3> masks;
    if (!l.frames.empty()) {
      // The three keyframes in one batch (eval-mode BatchNorm makes that exact); with the train-mode quirk
      // each frame alone, so that its batch statistics are its own as in the reference.
      torch::Tensor fgbg;  // (frames, 2, H, W)
      if (bn_train) {
        std::vector<torch::Tensor> outs;
        for (std::int64_t q = 0; q < l.bev.size(0); ++q) outs.push_back(forward(c, net, l.bev.narrow(0, q, 1)).fgbg);
        fgbg = torch::cat(outs);
      } else {
        fgbg = forward(c, net, l.bev).fgbg;
      }
      const auto fg = (fgbg.select(1, 1) > fgbg.select(1, 0)).to(torch::kUInt8).contiguous();  // (frames, H, W)
      for (std::size_t q = 0; q < l.frames.size(); ++q) {
        const int k = l.frames[q];
        const Frame& f = l.s.frames[k];
        const auto* fp = fg.data_ptr<std::uint8_t>() + std::int64_t(q) * H * W;
        masks[std::size_t(k)].resize(f.size());
        for (std::size_t i = 0; i < f.size(); ++i) {
          masks[std::size_t(k)][i] = fp[c.grid.cell_x(f.xyz[3 * i]) * W + c.grid.cell_y(f.xyz[3 * i + 1])];
        }
      }
    }
    c.predicted_fg[items[n].name] = std::move(masks);
  }
}

// PreSegNet's validation score for model selection: FG accuracy + overall accuracy of the FG/BG map of
// each val sample's current keyframe, by the evaluator's cell rule (non-empty ROI cells, hard categories).
double presegnet_val_score(const Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& entries) {
  net.eval();
  torch::NoGradGuard ng;
  eval::Evaluator ev;
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y(), C = c.grid.size_z();
  std::vector<float> zeros(std::size_t(2 * H * W), 0.0f);
  for (const auto& e : entries) {
    const Sample s = load_sample(c, e, true);
    const Frame& f = s.frames[kCur];
    const auto occ = data::voxelize(f.xyz.data(), f.size(), c.grid);
    auto bev = torch::empty({1, 1, H, W, C}, torch::kFloat32);
    float* p = bev.data_ptr<float>();
    for (std::size_t i = 0; i < occ.size(); ++i) p[i] = float(occ[i]);
    const auto fgbg = forward(c, net, bev).fgbg[0].contiguous();
    eval::EvalSample es;
    es.steps = s.steps, es.H = int(H), es.W = int(W);
    es.gt_disp = s.gt_disp.data(), es.valid = s.valid.data(), es.pred = zeros.data();
    es.category = s.cat.data(), es.non_empty = s.non_empty.data(), es.fgbg = fgbg.data_ptr<float>();
    ev.add(es);
  }
  const auto m = ev.result();
  return m.fg_acc + m.overall_acc;
}

// The protocol's inputs of the evaluated samples, in the order of `eval metrics`'s batched npy files.
struct ExportBuffers {
  int steps = -1;
  bool fgbg = true;
  std::vector<float> gt, valid, pred, logits, cat, non_empty;
  std::vector<std::string> names;
};

// Evaluates `entries`; with `figure`, also the BEV motion-field data of the sample with the most moving
// cells (eval/figure.hpp); with `exported`, keeps every sample's arrays.
json evaluate(const Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& entries, json* figure = nullptr,
              ExportBuffers* exported = nullptr) {
  net.eval();
  torch::NoGradGuard ng;
  eval::Evaluator ev;
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y();
  std::size_t best_moving = 0;
  for (const auto& e : entries) {
    const Sample s = load_sample(c, e, true);
    const auto out = forward(c, net, s.bev.unsqueeze(0));
    const auto disp = out.disp[0].contiguous();
    torch::Tensor fgbg;
    if (out.fgbg.defined()) fgbg = out.fgbg[0].contiguous();
    eval::EvalSample es;
    es.steps = s.steps, es.H = int(H), es.W = int(W);
    es.gt_disp = s.gt_disp.data(), es.valid = s.valid.data(), es.pred = disp.data_ptr<float>();
    es.category = s.cat.data(), es.non_empty = s.non_empty.data();
    if (fgbg.defined()) es.fgbg = fgbg.data_ptr<float>();
    ev.add(es);
    if (exported) {
      if (exported->steps >= 0 && exported->steps != s.steps)
        throw InputError(e.file.string() + ": " + std::to_string(s.steps) + " future sweeps, the samples before it " +
                         std::to_string(exported->steps));
      exported->steps = s.steps;
      exported->fgbg = exported->fgbg && fgbg.defined();
      const std::size_t hw = std::size_t(H * W);
      auto put = [](std::vector<float>& v, const float* p, std::size_t n) { v.insert(v.end(), p, p + n); };
      put(exported->gt, s.gt_disp.data(), s.gt_disp.size());
      put(exported->valid, s.valid.data(), s.valid.size());
      put(exported->pred, disp.data_ptr<float>(), 2 * hw);
      if (fgbg.defined()) put(exported->logits, fgbg.data_ptr<float>(), 2 * hw);
      put(exported->cat, s.cat.data(), s.cat.size());
      put(exported->non_empty, s.non_empty.data(), s.non_empty.size());
      exported->names.push_back(e.name);
    }
    if (figure) {
      const std::size_t moving = eval::moving_cells(es);
      if (figure->is_null() || moving > best_moving) {
        best_moving = moving;
        *figure = eval::bev_figure_data(es, e.name, c.grid.voxel[0], c.grid.x_range[0], c.grid.y_range[0]);
        (*figure)["method"] = c.cfg.method;
      }
    }
  }
  json m = ev.result().to_json();
  m["samples"] = entries.size();
  return m;
}

}  // namespace

void check_experiment(const config::ResolvedExperiment& exp) {
  // The penalty registry holds torch functions, so the config layer cannot check the name.
  try {
    (void)loss::penalties().get(exp.config.loss.shape.penalty.name);
  } catch (const InputError& e) {
    throw InputError(std::string("loss.penalty.name: ") + e.what());
  }
}

namespace {

Context make_context(const config::ResolvedExperiment& exp, const fs::path& cache_override) {
  Context c;
  c.cfg = exp.config;
  check_experiment(exp);
  c.method = methods().get(c.cfg.method);
  if (c.method.model.empty()) {
    if (c.cfg.model.name == "presegnet") throw InputError("model.name: raw_points trains weakmotionnet or selfmotionnet, not presegnet");
    c.method.model = c.cfg.model.name;
    c.method.seg_loss = c.method.model == "weakmotionnet";
  } else if (c.method.points == PointSet::kForeground && c.cfg.model.name == "selfmotionnet") {
    // WeakMotion-FB "without the segmentation head" (Table 6 rows a-h): FG masks supervise, no L_cls.
    c.method.model = "selfmotionnet";
    c.method.seg_loss = false;
  } else if (c.cfg.model.name != c.method.model) {
    throw InputError("model.name: method " + c.cfg.method + " trains " + c.method.model + ", the config names " +
                     c.cfg.model.name);
  }
  c.grid = data::grid_of(c.cfg.data);
  c.hash = data::data_config_hash(c.cfg.data, c.cfg.data.dataset, c.cfg.data.version);
  const fs::path cache = cache_override.empty() ? data::default_cache_dir(c.cfg.runtime.cache_dir, c.cfg.data) : cache_override;
  c.cache = data::open_cache(cache, c.hash);
  c.threads = ThreadBudget::resolve(c.cfg.runtime.threads).total;
  return c;
}

// Which keyframes carry partial labels, and omega per training sample (spec section 4 and Q9).
void assign_annotations(Context& c, const std::vector<data::CacheEntry>& train) {
  if (c.cfg.data.annotation_mode == "per_frame") {
    for (const auto& e : train) {
      const auto f = data::CacheFile::open(e.file, c.hash, false);
      for (const char* k : kFrameKeys)
        if (f.meta()["frames"][k].value("present", false)) c.annotated.insert(f.meta()["frames"][k]["token"].get<std::string>());
    }
    return;
  }
  // one_frame_per_sequence: chunks of 10 consecutive training samples of a scene, one seeded pick each.
  std::map<int, std::vector<const data::CacheEntry*>> by_scene;
  for (const auto& e : train) by_scene[e.scene].push_back(&e);
  for (auto& [scene, list] : by_scene) {
    std::sort(list.begin(), list.end(), [](auto* a, auto* b) { return a->k < b->k; });
    for (std::size_t i = 0; i < list.size(); i += 10) {
      const std::size_t n = std::min<std::size_t>(10, list.size() - i);
      std::mt19937_64 rng(mix(std::uint64_t(c.cfg.data.annotation_seed), mix(std::uint64_t(scene), i)));
      const std::size_t pick = i + std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
      for (std::size_t j = i; j < i + n; ++j) c.omega[list[j]->name] = j == pick ? 1.0 : 0.0;
      const auto f = data::CacheFile::open(list[pick]->file, c.hash, false);
      c.annotated.insert(f.meta()["frames"]["cur"]["token"].get<std::string>());
    }
  }
}

}  // namespace

RunResult train_run(const config::ResolvedExperiment& exp, const TrainOptions& opt) {
  loss::ensure_registries();
  Context c = make_context(exp, opt.cache);
  const auto& train_items = c.cache.split("train");
  (void)c.cache.split("val");
  (void)c.cache.split("test");
  ThreadBudget{c.threads}.apply_to_torch();

  RunResult res;
  res.run_id = exp.run_id;
  res.dir = fs::path(c.cfg.runtime.runs_dir) / exp.run_id;
  fs::create_directories(res.dir);
  // One process per run folder: a second `train` of the same experiment (or `config reindex`) must not
  // write into a run that is being trained.
  auto lock_run = [](const fs::path& dir) {
    long holder = 0;
    auto lock = FolderLock::try_acquire(dir, &holder);
    // A holder that is dying (a sweep's child killed with its runner) lets go within milliseconds.
    for (int i = 0; i < 50 && !lock; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      lock = FolderLock::try_acquire(dir, &holder);
    }
    if (!lock) {
      throw RuntimeFailure(dir.string() + ": being trained by another motionlab process" +
                           (holder > 0 ? " (pid " + std::to_string(holder) + ")" : std::string()) +
                           "; wait for it to end or stop it");
    }
    return std::move(*lock);
  };
  FolderLock lock = lock_run(res.dir);
  write_file_atomic(res.dir / "config.yaml", config::to_yaml(exp.full));
  write_file_atomic(res.dir / "config.json", json{{"run_id", exp.run_id}, {"group_id", exp.group_id}, {"canonical", exp.canonical},
                                                  {"full", exp.full}}.dump(2) + "\n");
  if (fs::exists(res.dir / "status.json")) {
    const json st = json::parse(read_file(res.dir / "status.json"));
    if (st.value("data_hash", std::string()) != c.hash) {
      // The dataset or its cache changed under the same config: the old run no longer describes it.
      // Keep it (renamed), start afresh.
      const fs::path aside = res.dir.string() + ".stale-" + std::to_string(std::time(nullptr));
      spdlog::warn("{}: trained on other data (hash {} vs {}); moved to {}", res.dir.string(),
                   st.value("data_hash", "").substr(0, 12), c.hash.substr(0, 12), aside.string());
      fs::rename(res.dir, aside);
      fs::create_directories(res.dir);
      lock = lock_run(res.dir);  // the old lock moved with the old folder
      write_file_atomic(res.dir / "config.yaml", config::to_yaml(exp.full));
    } else if (st.value("state", "") == "done" && fs::exists(res.dir / "metrics.json")) {
      spdlog::info("{}: already done", res.dir.string());
      res.state = "done";
      res.metrics = json::parse(read_file(res.dir / "metrics.json"));
      return res;
    }
  }
  write_status(res.dir, {{"state", "running"}, {"data_hash", c.hash}, {"started", provenance().to_json()}});
  assign_annotations(c, train_items);
  const auto t0 = std::chrono::steady_clock::now();
  json summary = json::object();

  // Stage 1: PreSegNet on the partially labelled keyframes (FB and CVPR with labels below 100%).
  const bool stage1 = c.method.presegnet && c.cfg.data.annotation_ratio < 1.0;
  if (stage1) {
    torch::manual_seed(std::uint64_t(c.cfg.seed) + 17);
    auto seg_net = model::make_network("presegnet", model_options(c, true));
    StageSpec st;
    st.name = "presegnet";
    st.epochs = c.cfg.train.stage1_epochs;
    st.batch_size = c.cfg.train.stage1_batch_size;
    st.per_epoch = c.cfg.train.stage1_samples_per_epoch;
    // Items: (sample, frame) pairs whose keyframe carries labels; the name encodes the frame.
    for (const auto& e : train_items) {
      const auto f = data::CacheFile::open(e.file, c.hash, false);
      for (int k = 0; k < 3; ++k) {
        const auto& m = f.meta()["frames"][kFrameKeys[k]];
        if (!m.value("present", false) || !m.value("labelled", false)) continue;
        if (!c.annotated.count(m["token"].get<std::string>())) continue;
        data::CacheEntry item = e;
        item.name = e.name + "#" + std::to_string(k);
        st.items.push_back(item);
      }
    }
    if (st.items.empty()) throw InputError("no labelled keyframes in the training split for PreSegNet");
    st.make = [&c](const std::vector<data::CacheEntry>& entries, int epoch) {
      Batch b;
      const auto t0b = std::chrono::steady_clock::now();
      const std::int64_t H = c.grid.size_x(), W = c.grid.size_y(), C = c.grid.size_z();
      std::vector<torch::Tensor> bevs;
      for (const auto& item : entries) {
        const int k = item.name.back() - '0';
        data::CacheEntry e = item;
        e.name = item.name.substr(0, item.name.size() - 2);
        const Sample s = load_sample(c, e, false);
        const Frame& f = s.frames[k];
        const auto occ = data::voxelize(f.xyz.data(), f.size(), c.grid);
        auto bev = torch::empty({1, H, W, C}, torch::kFloat32);
        float* p = bev.data_ptr<float>();
        for (std::size_t i = 0; i < occ.size(); ++i) p[i] = float(occ[i]);
        bevs.push_back(bev);
        std::vector<std::uint32_t> idx(f.size());
        std::iota(idx.begin(), idx.end(), 0u);
        idx = cap_indices(idx, std::max(c.cfg.data.seg_point_cap, 1) * 4 / 3,
                          mix(mix(std::uint64_t(c.cfg.seed), std::uint64_t(epoch)), str_hash(item.name)));
        loss::SegLossSample ss;
        ss.points = points_tensor(f, idx);
        ss.labels = torch::empty({std::int64_t(idx.size())}, torch::kUInt8);
        auto* lp = ss.labels.data_ptr<std::uint8_t>();
        for (std::size_t q = 0; q < idx.size(); ++q) lp[q] = partial_label(c, f, idx[q]);
        b.seg.push_back(std::move(ss));
      }
      b.bev = torch::stack(bevs);
      b.load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0b).count();
      return b;
    };
    st.step = [&c](model::NetworkImpl& net, Batch& b, int, std::map<std::string, double>& terms, StageTimes& t) {
      const auto f0 = std::chrono::steady_clock::now();
      const auto out = forward(c, net, b.bev);
      const auto f1 = std::chrono::steady_clock::now();
      auto l = loss::fgbg_seg_loss(out.fgbg, b.seg, c.cfg.loss.alpha_bg, c.grid);
      t.forward += std::chrono::duration<double>(f1 - f0).count();
      t.loss += std::chrono::duration<double>(std::chrono::steady_clock::now() - f1).count();
      terms["cls"] = l.item<double>();
      return l;
    };
    // Model selection by the validation FG + overall accuracy over the last 10 epochs (spec Q23).
    const auto val_items = c.cache.split("val");
    st.select_last = 10;
    st.select = [&c, val_items](model::NetworkImpl& net) { return presegnet_val_score(c, net, val_items); };
    if (!run_stage(c, seg_net, st, res.dir, opt.progress, &summary)) {
      res.state = "diverged";
      return res;
    }
    if (summary.contains("presegnet")) {
      const auto b = model::load_checkpoint(res.dir / "checkpoints" / "presegnet_best.pt", "presegnet");
      summary["presegnet"]["selected_epoch"] = b.meta.value("epoch", 0);
      summary["presegnet"]["select_score"] = b.meta.value("select_score", 0.0);
    }
    predict_fg_masks(c, *seg_net, train_items);
  }

  // Stage 2: the motion network.
  torch::manual_seed(std::uint64_t(c.cfg.seed));
  auto net = model::make_network(c.method.model, model_options(c, false));
  const loss::MotionLossOptions mopt = c.cfg.loss.options();
  StageSpec st;
  st.name = "motion";
  st.epochs = c.cfg.train.epochs;
  st.batch_size = c.cfg.train.batch_size;
  st.per_epoch = c.cfg.train.samples_per_epoch;
  st.items = train_items;
  st.make = [&c](const std::vector<data::CacheEntry>& e, int epoch) { return make_batch(c, e, epoch); };
  const bool self_only = c.method.name == "selfmotion_ng";
  st.step = [&c, mopt, self_only](model::NetworkImpl& net, Batch& b, int epoch, std::map<std::string, double>& terms,
                                  StageTimes& t) {
    const auto f0 = std::chrono::steady_clock::now();
    const auto out = forward(c, net, b.bev);
    const auto f1 = std::chrono::steady_clock::now();
    auto ml = loss::motion_loss(out.disp, b.motion, mopt, c.grid, epoch, c.threads);
    torch::Tensor total = self_only ? ml.total : c.cfg.train.beta2 * ml.total;
    for (const auto& [k, v] : ml.terms) terms[k] = v;
    terms["motion"] = ml.total.item<double>();
    if (c.method.seg_loss && out.fgbg.defined() && !b.seg.empty()) {
      auto cls = loss::fgbg_seg_loss(out.fgbg, b.seg, c.cfg.loss.alpha_bg, c.grid);
      terms["cls"] = cls.item<double>();
      total = total + c.cfg.train.beta1 * cls;
    }
    t.forward += std::chrono::duration<double>(f1 - f0).count();
    t.loss += std::chrono::duration<double>(std::chrono::steady_clock::now() - f1).count();
    return total;
  };
  if (!run_stage(c, net, st, res.dir, opt.progress, &summary)) {
    res.state = "diverged";
    return res;
  }
  model::save_checkpoint(res.dir / "checkpoints" / "final.pt", *net, {{"run_id", exp.run_id}});

  json figure;
  json metrics = evaluate(c, *net, c.cache.split("test"), &figure);
  if (!figure.is_null()) write_file_atomic(res.dir / "bev_figure.json", figure.dump() + "\n");
  metrics["split"] = "test";
  metrics["val"] = evaluate(c, *net, c.cache.split("val"));
  metrics["run_id"] = exp.run_id;
  metrics["data_hash"] = c.hash;
  metrics["method"] = c.cfg.method;
  metrics["training"] = summary;
  metrics["train_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_file_atomic(res.dir / "metrics.json", metrics.dump(2) + "\n");
  write_status(res.dir, {{"state", "done"}, {"data_hash", c.hash}, {"provenance", provenance().to_json()}});
  res.state = "done";
  res.metrics = metrics;
  return res;
}

namespace {

// Writes the buffers into a sibling temp folder, then renames it to `dir` (which must be absent or empty).
void write_export(const fs::path& dir, const ExportBuffers& b, const json& metrics, const std::string& run_id,
                  const std::string& split, std::int64_t H, std::int64_t W) {
  const auto N = std::int64_t(b.names.size()), S = std::int64_t(b.steps);
  const fs::path tmp = dir.parent_path() / (dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  try {
    auto npy = [&](const char* name, const std::vector<float>& v, std::vector<std::int64_t> shape) {
      write_npy(tmp / (std::string(name) + ".npy"), NpyArray::from(DType::kFloat32, std::move(shape), v));
    };
    npy("eval_gt_disp", b.gt, {N, S, H, W, 2});
    npy("eval_valid", b.valid, {N, S, H, W});
    npy("eval_pred_disp_0p5s", b.pred, {N, 2, H, W});
    if (b.fgbg) npy("eval_fgbg_logits", b.logits, {N, 2, H, W});
    npy("eval_cat_map", b.cat, {N, H, W, 5});
    npy("eval_non_empty", b.non_empty, {N, H, W});
    write_file_atomic(tmp / "eval_samples.json",
                      json{{"run_id", run_id}, {"split", split}, {"samples", b.names}}.dump(2) + "\n");
    write_file_atomic(tmp / "metrics.json", metrics.dump(2) + "\n");
    if (fs::exists(dir)) fs::remove(dir);  // empty (checked before evaluating)
    fs::rename(tmp, dir);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace

json evaluate_run(const fs::path& run_dir, const std::string& split, int threads, const fs::path& cache,
                  const EvalExport& exported) {
  const fs::path cfg_file = run_dir / "config.yaml";
  if (!fs::exists(cfg_file)) throw InputError(run_dir.string() + ": not a run folder (no config.yaml)");
  if (!exported.dir.empty() && fs::exists(exported.dir) &&
      (!fs::is_directory(exported.dir) || !fs::is_empty(exported.dir)))
    throw InputError(exported.dir.string() + ": --export folder exists and is not empty (nothing was overwritten)");
  const auto exp = config::resolve_experiment(cfg_file, {});
  Context c = make_context(exp, cache);
  if (threads > 0) c.threads = threads;
  ThreadBudget{c.threads}.apply_to_torch();
  const fs::path final_ckpt = run_dir / "checkpoints" / "final.pt";
  if (!fs::exists(final_ckpt)) throw InputError(run_dir.string() + ": no final checkpoint (training not finished)");
  auto loaded = model::load_checkpoint(final_ckpt, c.method.model);
  json figure;
  std::vector<data::CacheEntry> entries = c.cache.split(split);
  const bool subset = exported.max_samples > 0 && exported.max_samples < entries.size();
  if (subset) entries.resize(exported.max_samples);
  ExportBuffers buffers;
  json m = evaluate(c, *loaded.net, entries, subset ? nullptr : &figure, exported.dir.empty() ? nullptr : &buffers);
  if (!figure.is_null() && split == "test") write_file_atomic(run_dir / "bev_figure.json", figure.dump() + "\n");
  m["split"] = split;
  if (subset) m["subset_of_split"] = true;
  if (!exported.dir.empty()) write_export(exported.dir, buffers, m, exp.run_id, split, c.grid.size_x(), c.grid.size_y());
  return m;
}

}  // namespace motionlab::train

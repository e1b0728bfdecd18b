#include "train/presegnet.hpp"

#include <torch/torch.h>

#include <chrono>
#include <future>

#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>

#include <fstream>

#include "core/error.hpp"
#include "train/evaluate.hpp"
#include "core/fs.hpp"
#include "core/provenance.hpp"
#include "core/sha256.hpp"
#include "eval/metrics.hpp"
#include "model/checkpoint.hpp"
#include "train/distributed.hpp"
#include "train/stage.hpp"
#include "train/supervision.hpp"

namespace motionlab::train {

namespace {

// PreSegNet's validation score for model selection: FG accuracy + overall accuracy of the FG/BG map of
// each val sample's current keyframe, by the evaluator's cell rule (non-empty ROI cells, hard categories).
// PreSegNet's FG/BG accuracy on the entries' current keyframes (the paper's Table 8 reads it on val).
eval::Metrics val_accuracy(const Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& entries) {
  net.eval();
  torch::NoGradGuard ng;
  eval::Evaluator ev(eval_options(c.cfg));
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y();
  std::vector<float> zeros(std::size_t(2 * H * W), 0.0f);
  for (const auto& e : entries) {
    const Sample s = load_sample(c, e, true);
    const auto bev = occupancy_tensor(s.frame(data::kCurFrame).xyz, c.grid).unsqueeze(0);
    const auto fgbg = forward(c, net, bev).fgbg[0].to(torch::kCPU).contiguous();
    eval::EvalSample es;
    es.steps = s.gt.steps, es.H = int(H), es.W = int(W);
    es.gt_disp = s.gt.disp.data(), es.valid = s.gt.valid.data(), es.pred = zeros.data();
    es.category = s.gt.category.data(), es.non_empty = s.gt.non_empty.data(), es.fgbg = fgbg.data_ptr<float>();
    ev.add(es);
  }
  return ev.result();
}

double val_score(const Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& entries) {
  const auto m = val_accuracy(c, net, entries);
  return m.fg_acc + m.overall_acc;
}

struct LabelledFrame {
  data::CacheEntry sample;
  int frame = data::kCurFrame;
};

namespace fs = std::filesystem;
using json = nlohmann::json;

// Stage-1 reuse. PreSegNet's training reads none of the motion stage's keys, and on one build, thread count
// and device it is deterministic (the presegnet_best.pt of Table 6's six rows at one seed are the same
// bytes), so the runs of a loss ablation at one seed (and WeakMotion-FB and the CVPR WeakMotion, which
// both call this) share it: the first one to finish stage 1 records it
// under <cache_dir>/stage1/<key>/ and the others load it. The identity is the canonical form without the
// keys only the motion stage reads, plus what else decides the numbers; a key added later that only the
// motion stage reads is still in it, which costs reuse, never a wrong one.
json stage1_identity(const Context& c) {
  json k = c.canonical;
  if (k.contains("loss")) {
    json l = json::object();
    if (k["loss"].contains("alpha_bg")) l["alpha_bg"] = k["loss"]["alpha_bg"];  // the FG/BG loss's BG weight
    k["loss"] = l;
  }
  if (k.contains("model")) k["model"].erase("name");  // the motion network
  k.erase("method");  // WeakMotion-FB and the CVPR WeakMotion both run this function, which never reads it
  if (k.contains("train"))
    for (const char* t : {"epochs", "batch_size", "samples_per_epoch", "beta1", "beta2"}) k["train"].erase(t);
  const Provenance p = provenance();
  const dist::Group* g = dist::current();
  k["stage1"] = {{"data_hash", c.hash},
                 {"build", p.git_sha + (p.git_dirty ? "+" + p.git_diff_sha256 : "")},
                 {"libtorch", p.libtorch},
                 {"cpu", p.cpu.kind()},  // a stage 1 of another CPU kind differs by about the seed noise
                 {"threads", at::get_num_threads()},
                 {"device", c.device.is_cuda() ? "cuda" : "cpu"},  // the type: each rank has its own GPU
                 {"ranks", g ? g->world() : 1}};
  return k;
}

fs::path stage1_dir(const Context& c, const json& identity) {
  return fs::path(c.cfg.runtime.cache_dir) / "stage1" / sha256_hex(identity.dump()).substr(0, 24);
}

bool stage1_reusable(const Context& c) {
  const Provenance p = provenance();
  return c.cfg.runtime.reuse_presegnet && !p.git_sha.empty() && p.git_sha != "unknown";
}

// The recorded stage 1 of `identity`: its stage1.json (log lines, summary, source run), its weights loaded
// into `net`; or nothing when there is none or it does not read back (a warning: then stage 1 trains).
std::optional<json> find_stage1(const Context& c, const json& identity, model::NetworkImpl& net) {
  const fs::path dir = stage1_dir(c, identity);
  if (!fs::exists(dir / "stage1.json")) return std::nullopt;
  try {
    json r = json::parse(read_file(dir / "stage1.json"));
    if (r.at("identity") != identity) return std::nullopt;  // a hash prefix shared by another identity
    auto loaded = model::load_checkpoint(dir / "presegnet_best.pt", "presegnet");
    copy_weights(*loaded.net, net);
    return r;
  } catch (const std::exception& e) {
    spdlog::warn("{}: recorded PreSegNet not usable ({}); training stage 1", dir.string(), e.what());
    return std::nullopt;
  }
}

// Records this run's finished stage 1 (rank 0): presegnet_best.pt, its train.jsonl lines and its summary,
// in a folder that appears whole (renamed into place) or not at all; a record already there stays.
void record_stage1(const Context& c, const json& identity, const RunFolder& run) {
  const fs::path dir = stage1_dir(c, identity);
  if (fs::exists(dir)) return;
  // Folders of recorders that were killed before their rename ("<key>.tmp-<pid>", the pid gone) go first.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir.parent_path(), ec)) {
    const std::string n = e.path().filename().string();
    const auto t = n.find(".tmp-");
    if (t == std::string::npos) continue;
    const long pid = std::atol(n.c_str() + t + 5);
    if (pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
  }
  const fs::path tmp = dir.string() + ".tmp-" + std::to_string(::getpid());
  try {
    json lines = json::array();
    std::ifstream in(run.dir / "train.jsonl");
    for (std::string line; std::getline(in, line);) {
      if (line.empty()) continue;
      json j = json::parse(line);
      if (j.value("stage", "") == "presegnet") lines.push_back(std::move(j));
    }
    fs::remove_all(tmp);
    fs::create_directories(tmp);
    fs::copy_file(run.dir / "checkpoints" / "presegnet_best.pt", tmp / "presegnet_best.pt");
    const json rec = {{"identity", identity},
                      {"source_run", run.dir.filename().string()},
                      {"log", lines},
                      {"summary", run.summary->value("presegnet", json::object())}};
    write_file_atomic(tmp / "stage1.json", rec.dump(1) + "\n");
    fs::rename(tmp, dir, ec);  // another run recorded the same stage 1 first: keep that one
    if (ec) fs::remove_all(tmp, ec);
  } catch (const std::exception& e) {
    fs::remove_all(tmp, ec);
    spdlog::warn("{}: could not record PreSegNet for reuse ({})", dir.string(), e.what());
  }
}

// Takes the recorded stage 1 into this run: the weights into `net` on the ranks other than 0 (rank 0's
// came with find_stage1), and on rank 0 the checkpoint into the run folder, the log lines (marked
// `reused_from`) into train.jsonl in place of any of an earlier attempt, the summary into metrics.json's
// training.presegnet.
void reuse_stage1(const Context& c, const json& identity, const json& rec, model::NetworkImpl& net, const RunFolder& run) {
  const fs::path dir = stage1_dir(c, identity);
  const dist::Group* g = dist::current();
  if (g && g->rank() != 0) {
    auto loaded = model::load_checkpoint(dir / "presegnet_best.pt", "presegnet");
    copy_weights(*loaded.net, net);
    return;
  }
  const std::string source = rec.value("source_run", "");
  fs::create_directories(run.dir / "checkpoints");
  // The temp name is write_file_atomic's, whose leftovers a killed run's next attempt removes.
  const fs::path best = run.dir / "checkpoints" / "presegnet_best.pt";
  const fs::path tmp = run.dir / "checkpoints" / (".presegnet_best.pt.tmp" + std::to_string(::getpid()) + "_0");
  // Removed first, then created exclusively (copy_file without overwrite opens with O_EXCL): a link planted
  // at the temp name is not followed.
  fs::remove(tmp);
  fs::copy_file(dir / "presegnet_best.pt", tmp);
  fs::rename(tmp, best);
  const fs::path log = run.dir / "train.jsonl";
  drop_lines_from(log, "presegnet", 1);
  for (json line : rec.at("log")) {
    line["reused_from"] = source;
    append_line(log, line);
  }
  if (run.summary) {
    json sm = rec.value("summary", json::object());
    sm["reused_from"] = source;
    (*run.summary)["presegnet"] = sm;
  }
  spdlog::info("{}: PreSegNet reused from run {} (the same stage-1 computation; runtime.reuse_presegnet=false "
               "trains it again)", run.dir.string(), source.substr(0, 12));
}

}  // namespace

namespace {

// A recorded stage 1 of the same computation, when there is one to reuse: rank 0 decides, the other ranks
// read the same record.
std::optional<json> stage1_to_reuse(Context& c, const json& identity, model::NetworkImpl& seg_net) {
  dist::Group* g = dist::current();
  std::optional<json> rec;
  if (!g || g->rank() == 0) rec = find_stage1(c, identity, seg_net);
  if (!g) return rec;
  bool reuse = rec.has_value();
  std::vector<torch::Tensor> flag{torch::tensor({reuse ? 1.0 : 0.0}, torch::kFloat64)};
  g->broadcast(flag);
  reuse = flag[0].item<double>() > 0;
  if (!reuse) return std::nullopt;
  if (!rec) rec = json::parse(read_file(stage1_dir(c, identity) / "stage1.json"));
  return rec;
}

// PreSegNet's stage: its items are the (sample, keyframe) pairs whose keyframe carries labels, its loss the
// FG/BG cross-entropy, its selection the validation FG + overall accuracy over the last 10 epochs (Q23).
StageSpec presegnet_spec(Context& c, const std::vector<data::CacheEntry>& train_items, const std::vector<data::CacheEntry>& val_items) {
  auto frames = std::make_shared<std::vector<LabelledFrame>>();
  for (const auto& e : train_items) {
    const auto rec = data::read_sample(data::CacheFile::open(e.file, c.hash, false), data::SampleParts::headers());
    for (int k = 0; k < 3; ++k) {
      const auto& f = rec.frames[std::size_t(k)];
      if (f.present && f.labelled && c.annotated.count(f.token)) frames->push_back({e, k});
    }
  }
  if (frames->empty()) throw InputError("no labelled keyframes in the training split for PreSegNet");
  StageSpec st;
  st.name = "presegnet";
  st.epochs = c.cfg.train.stage1_epochs;
  st.batch_size = c.cfg.train.stage1_batch_size;
  st.per_epoch = c.cfg.train.stage1_samples_per_epoch;
  st.order_salt = 1000000;
  st.items = frames->size();
  st.make = [&c, frames](const std::vector<std::size_t>& picks, int epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    Batch b;
    std::vector<torch::Tensor> bevs;
    for (std::size_t i : picks) {
      const LabelledFrame& lf = (*frames)[i];
      const Sample s = load_sample(c, lf.sample, false);
      const auto& f = s.frame(lf.frame);
      bevs.push_back(occupancy_tensor(f.xyz, c.grid));
      // The draw's seed names the keyframe as "<sample>#<frame>" (the run ids' results depend on it).
      const std::string item = lf.sample.name + "#" + std::to_string(lf.frame);
      b.seg.push_back(seg_sample(c, f, std::max(c.cfg.data.seg_point_cap, 1) * 4 / 3,
                                 mix(mix(std::uint64_t(c.cfg.seed), std::uint64_t(epoch)), str_hash(item)), 1.0));
    }
    b.bev = torch::stack(bevs);
    b.load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return b;
  };
  st.step = [&c](model::NetworkImpl& net, Batch& b, int, Terms& terms, StageTimes& t) {
    const auto f0 = std::chrono::steady_clock::now();
    const auto out = forward(c, net, b.bev);
    const auto f1 = std::chrono::steady_clock::now();
    auto l = loss::fgbg_seg_loss(out.fgbg, b.seg, c.cfg.loss.alpha_bg, c.grid);
    t.forward += std::chrono::duration<double>(f1 - f0).count();
    t.loss += std::chrono::duration<double>(std::chrono::steady_clock::now() - f1).count();
    terms["cls"] = l.item<double>();
    return l;
  };
  st.select_last = 10;
  st.select = [&c, val_items](model::NetworkImpl& net) { return val_score(c, net, val_items); };
  return st;
}

// The summary of the selected PreSegNet: its epoch and score, and its accuracy on the validation split
// (Table 8; the store imports it as presegnet.bg_acc / fg_acc / overall_acc).
void summarise_presegnet(Context& c, model::NetworkImpl& seg_net, const std::vector<data::CacheEntry>& val_items, const RunFolder& run) {
  const auto b = model::load_checkpoint(run.dir / "checkpoints" / "presegnet_best.pt", "presegnet");
  (*run.summary)["presegnet"]["selected_epoch"] = b.meta.value("epoch", 0);
  (*run.summary)["presegnet"]["select_score"] = b.meta.value("select_score", 0.0);
  if (!val_items.empty()) {
    const auto m = val_accuracy(c, seg_net, val_items);
    (*run.summary)["presegnet"]["val"] = {{"bg_acc", m.bg_acc}, {"fg_acc", m.fg_acc}, {"overall_acc", m.overall_acc}};
  }
}

}  // namespace

bool presegnet_stage(Context& c, const RunFolder& run) {
  const auto& train_items = c.cache.split("train");
  torch::manual_seed(std::uint64_t(c.cfg.seed) + 17);
  auto seg_net = model::make_network("presegnet", model_options(c, true));
  seg_net->to(c.device);
  const bool reusable = stage1_reusable(c);
  const json identity = reusable ? stage1_identity(c) : json();
  if (reusable) {
    if (const auto rec = stage1_to_reuse(c, identity, *seg_net)) {
      reuse_stage1(c, identity, *rec, *seg_net, run);
      predict_fg_masks(c, *seg_net, train_items);
      return true;
    }
  }
  // A stage resumed from an earlier process's checkpoint may have been trained by another build: only a
  // stage 1 trained here from its first epoch is recorded for reuse.
  const bool fresh = !fs::exists(run.dir / "checkpoints" / "presegnet_last.pt") &&
                     !fs::exists(run.dir / "checkpoints" / "presegnet_prev.pt");
  const auto val_items = c.cache.split("val");
  const StageSpec st = presegnet_spec(c, train_items, val_items);
  if (!run_stage(c, seg_net, st, run)) return false;
  if (run.summary && run.summary->contains("presegnet")) {
    summarise_presegnet(c, *seg_net, val_items, run);
    if (reusable && fresh) record_stage1(c, identity, run);
  }
  predict_fg_masks(c, *seg_net, train_items);
  return true;
}

void predict_fg_masks(Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& items) {
  const bool bn_train = c.cfg.train.presegnet_bn_train_mode;
  if (bn_train) net.train();
  else net.eval();
  torch::NoGradGuard ng;
  if (items.empty()) return;
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y();
  struct Loaded {
    Sample s;
    std::vector<int> frames;  // present, non-empty keyframes
    torch::Tensor bev;        // (frames, 1, H, W, C)
  };
  // Loading and voxelising the next sample overlaps the forward pass of this one.
  auto load = [&c](const data::CacheEntry& e) {
    Loaded l{load_sample(c, e, false), {}, {}};
    std::vector<torch::Tensor> bevs;
    for (int k = 0; k < 3; ++k) {
      const auto& f = l.s.frame(k);
      if (!f.present || f.size() == 0) continue;
      bevs.push_back(occupancy_tensor(f.xyz, c.grid));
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
      const auto fg = (fgbg.select(1, 1) > fgbg.select(1, 0)).to(torch::kCPU, torch::kUInt8).contiguous();  // (frames, H, W)
      for (std::size_t q = 0; q < l.frames.size(); ++q) {
        const int k = l.frames[q];
        const auto& f = l.s.frame(k);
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

}  // namespace motionlab::train

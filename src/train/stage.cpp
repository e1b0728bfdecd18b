#include "train/stage.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <future>
#include <numeric>
#include <optional>
#include <random>

#include "core/error.hpp"
#include "core/signals.hpp"
#include "core/fs.hpp"
#include "core/progress.hpp"
#include "core/torch_compat.hpp"
#include "model/checkpoint.hpp"
#include "model/sync_bn.hpp"
#include "train/distributed.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::train {

json StageTimes::to_json() const {
  json j = {{"data_wait_s", data}, {"forward_s", forward}, {"loss_s", loss}, {"backward_s", backward}, {"optimizer_s", step}};
  if (sync > 0) j["gradient_sum_s"] = sync;
  return j;
}

void copy_weights(model::NetworkImpl& from, model::NetworkImpl& to) {
  torch::NoGradGuard ng;
  auto src = model::state_dict(from);
  auto dst = model::state_dict(to);
  for (std::size_t i = 0; i < dst.size(); ++i) dst[i].second.copy_(src[i].second);
}

namespace {

void set_lr(torch::optim::Adam& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

double lr_at(const config::TrainConfig& t, int epoch) {  // epoch 1-based; decays after each milestone epoch
  double lr = t.lr;
  for (int m : t.milestones)
    if (epoch > m) lr *= t.gamma;
  return lr;
}

// Crash injection for the resume tests: MOTIONLAB_TEST_KILL_AT=<stage>:<epoch>:<batch> sends SIGKILL there.
std::optional<std::pair<int, int>> kill_point(const std::string& stage) {
  const char* k = std::getenv("MOTIONLAB_TEST_KILL_AT");
  if (!k) return std::nullopt;
  const std::string spec = k;
  const auto a = spec.find(':'), b = spec.rfind(':');
  if (a == std::string::npos || b <= a || spec.substr(0, a) != stage) return std::nullopt;
  // MOTIONLAB_TEST_KILL_RANK=<r>: only that rank of a data-parallel run.
  if (const char* r = std::getenv("MOTIONLAB_TEST_KILL_RANK"); r && dist::current() && std::atoi(r) != dist::current()->rank())
    return std::nullopt;
  return std::make_pair(std::stoi(spec.substr(a + 1, b - a - 1)), std::stoi(spec.substr(b + 1)));
}

// Moves an unreadable file aside (<file>.corrupt, kept for a look) with one warning.
void set_aside(const fs::path& file, const std::string& why, const std::string& then) {
  if (dist::current() && dist::current()->rank() != 0) return;  // rank 0 moves it and says so
  std::string reason = why.substr(0, why.find('\n'));
  const fs::path aside = file.string() + ".corrupt";
  std::error_code ec;
  fs::rename(file, aside, ec);
  spdlog::warn("{}: unreadable ({}); moved to {}, {}", file.string(), reason, aside.filename().string(), then);
}

// Adam's moments where the parameters are (a checkpoint loads on the host; one device per training). The
// state map's key type differs between LibTorch versions: it is not used.
void move_adam_state(torch::optim::Adam& opt) {
  if (opt.param_groups().empty() || opt.param_groups()[0].params().empty()) return;
  const torch::Device dev = opt.param_groups()[0].params()[0].device();
  for (auto& kv : opt.state()) {
    auto& st = static_cast<torch::optim::AdamParamState&>(*kv.second);
    st.exp_avg(st.exp_avg().to(dev));
    st.exp_avg_sq(st.exp_avg_sq().to(dev));
    if (st.max_exp_avg_sq().defined()) st.max_exp_avg_sq(st.max_exp_avg_sq().to(dev));
  }
}

// Loads a stage checkpoint's weights and optimizer state into `net` and `opt`; its epoch, or nothing (the
// file set aside, `net` and `opt` as they were) when it is missing or unreadable.
std::optional<int> resume_from(const fs::path& path, model::NetworkImpl& net, torch::optim::Adam& opt, const std::string& then) {
  if (!fs::exists(path)) return std::nullopt;
  try {
    auto loaded = model::load_checkpoint(path, net.name());
    torch::optim::Adam probe(loaded.net->parameters(), static_cast<const torch::optim::AdamOptions&>(opt.defaults()));
    if (!model::load_optimizer_state(path, probe)) throw InputError("no optimizer state");
    copy_weights(*loaded.net, net);
    if (!model::load_optimizer_state(path, opt)) throw InputError("no optimizer state");
    move_adam_state(opt);
    return loaded.meta.value("epoch", 0);
  } catch (const std::exception& e) {
    set_aside(path, e.what(), then);
    return std::nullopt;
  }
}

}  // namespace

std::string zero_motion_warning(const loss::MotionLossOptions& loss, int epoch, const Terms& epoch_terms) {
  const auto it = epoch_terms.find("motion_length");
  if (it == epoch_terms.end() || epoch < loss.penalty_warmup_epochs + 3 || !(it->second < kZeroMotionLength)) return {};
  char len[32];
  std::snprintf(len, sizeof len, "%.4f", it->second);
  std::string w = "motion epoch " + std::to_string(epoch) + ": the supervised points' predicted motion averages " + len +
                  " m per 0.5 s, the network sits at zero motion (it will score as the zero predictor unless it leaves)";
  const bool bounded = loss::penalty_catalog().get(loss.penalty.name).bounded(loss.penalty);
  if (bounded && loss.penalty_warmup_epochs == 0)
    w += "; a bounded penalty (" + loss.penalty.name +
         ") has almost no gradient for metre-long residuals there: loss.penalty_warmup_epochs: 2 starts on L1 "
         "(docs/old-data/findings-40-scenes.md)";
  return w;
}

namespace {

// The ranks of a training: its data-parallel group, or this process alone, where every collective is a
// no-op and the stage loop reads the same either way.
class Ranks {
 public:
  explicit Ranks(dist::Group* g) : g_(g) {}
  bool lead() const { return !g_ || g_->rank() == 0; }  // writes the files
  int world() const { return g_ ? g_->world() : 1; }
  // Every rank read the same checkpoint (or none): the same epoch, weights and optimizer state.
  void agree_on_start(int start, model::NetworkImpl& net, const std::string& stage, const fs::path& dir) const {
    if (!g_) return;
    const auto [lo, hi] = dist::range_across(*g_, {double(start)});
    if (lo != hi)
      throw RuntimeFailure(g_->who() + ": the ranks resume " + stage + " from different epochs (" + std::to_string(int(lo[0])) +
                           " to " + std::to_string(int(hi[0])) + "); is " + dir.string() + " on a file system every rank sees?");
    dist::broadcast_module(*g_, net);
  }
  // This rank's share of each batch; a rank left without one (a last batch smaller than the ranks) takes
  // the batch's first item as a stand-in that contributes nothing. Alone: the whole batch.
  std::vector<std::size_t> take_shares(std::vector<std::vector<std::size_t>>& batches) const {
    std::vector<std::size_t> share(batches.size(), 0);
    for (std::size_t bi = 0; bi < batches.size(); ++bi) {
      auto& b = batches[bi];
      if (!g_) {
        share[bi] = b.size();
        continue;
      }
      const auto [lo, hi] = dist::shard(b.size(), g_->rank(), g_->world());
      share[bi] = hi - lo;
      b = lo == hi ? std::vector<std::size_t>{b.front()} : std::vector<std::size_t>(b.begin() + std::ptrdiff_t(lo), b.begin() + std::ptrdiff_t(hi));
    }
    return share;
  }
  // BatchNorm statistics over every rank's share, through forward and backward (alone: none).
  void open_batch_norm(std::optional<model::SyncBatchNormScope>& scope, std::size_t share) const {
    if (g_) scope.emplace(dist::sum_across(*g_), share > 0);
  }
  // The batch's loss: the share-weighted mean of the ranks' losses (each a mean over its samples), with
  // `loss` scaled by this rank's share so that the summed gradients are the whole batch's. NaN when a rank's
  // loss is not finite. Alone, an undefined loss (nothing supervises the batch) is skipped: nullopt.
  std::optional<double> batch_loss(torch::Tensor& loss, std::size_t share, const std::string& stage) const {
    if (!g_) {
      if (!loss.defined()) return std::nullopt;
      return loss.item<double>();
    }
    if (!loss.defined()) throw RuntimeFailure(g_->who() + ": " + stage + ": a batch without a loss cannot be trained data-parallel");
    const double mine = share > 0 ? loss.item<double>() : 0.0;
    std::vector<torch::Tensor> agg{torch::tensor({double(share), mine * double(share), std::isfinite(mine) ? 0.0 : 1.0}, torch::kFloat64)};
    g_->sum(agg);
    const double n = agg[0][0].item<double>();
    loss = loss * (double(share) / n);
    return agg[0][2].item<double>() > 0 ? std::nan("") : agg[0][1].item<double>() / n;
  }
  void sum_gradients(const std::vector<torch::Tensor>& params) const {
    if (g_) dist::sum_gradients(*g_, params);
  }
  void check_in_sync(model::NetworkImpl& net, const std::string& when) const {
    if (g_) dist::check_in_sync(*g_, net, when);
  }
  void broadcast(model::NetworkImpl& net) const {
    if (g_) dist::broadcast_module(*g_, net);
  }
  void annotate(json& j) const {  // train.jsonl lines and the stage summary name the rank count
    if (g_) j["ranks"] = g_->world();
  }

 private:
  dist::Group* g_;
};

// The files of a stage in the run folder.
struct StageFiles {
  fs::path dir, last, prev, best, log;
  StageFiles(const fs::path& d, const std::string& stage)
      : dir(d), last(d / "checkpoints" / (stage + "_last.pt")), prev(d / "checkpoints" / (stage + "_prev.pt")),
        best(d / "checkpoints" / (stage + "_best.pt")), log(d / "train.jsonl") {}
};

struct Selection {
  double best_score = -1;
  int best_epoch = 0;
};

// Where the stage resumes: the epoch after its last readable checkpoint (the last, else the one before
// it), 1 without one. The best-so-far checkpoint first: when it cannot be read, the selection over the last
// epochs cannot be resumed either, so the stage starts again from its first epoch.
int resume_stage(const StageSpec& st, const StageFiles& f, model::NetworkImpl& net, torch::optim::Adam& opt, Selection& sel,
                 bool lead) {
  if (st.select && fs::exists(f.best)) {
    try {
      const auto best = model::load_checkpoint(f.best, net.name());
      sel.best_score = best.meta.value("select_score", -1.0);
      sel.best_epoch = best.meta.value("epoch", 0);
    } catch (const std::exception& e) {
      set_aside(f.best, e.what(), "starting the stage again");
      return 1;
    }
  }
  for (const fs::path& p : {f.last, f.prev}) {
    if (const auto epoch = resume_from(p, net, opt, p == f.last ? "trying the previous checkpoint" : "starting the stage again")) {
      if (lead)
        spdlog::info("{}: resuming {} from epoch {}{}", f.dir.string(), st.name, *epoch + 1, p == f.prev ? " (the previous checkpoint)" : "");
      return *epoch + 1;
    }
  }
  return 1;
}

// The epoch's draw (a function of seed and epoch: a resumed run sees the same batches), its batches and
// this rank's share of each.
struct EpochPlan {
  std::vector<std::size_t> order;
  std::vector<std::vector<std::size_t>> batches;
  std::vector<std::size_t> share;
};

EpochPlan plan_epoch(const Context& c, const StageSpec& st, int epoch, const Ranks& ranks) {
  EpochPlan p;
  p.order.resize(st.items);
  std::iota(p.order.begin(), p.order.end(), 0);
  std::mt19937_64 rng(mix(std::uint64_t(c.cfg.seed), std::uint64_t(epoch) + std::uint64_t(st.order_salt)));
  std::shuffle(p.order.begin(), p.order.end(), rng);
  if (st.per_epoch > 0 && std::size_t(st.per_epoch) < p.order.size()) p.order.resize(std::size_t(st.per_epoch));
  for (std::size_t i = 0; i < p.order.size(); i += std::size_t(st.batch_size)) {
    p.batches.emplace_back(p.order.begin() + std::ptrdiff_t(i),
                           p.order.begin() + std::ptrdiff_t(std::min(p.order.size(), i + std::size_t(st.batch_size))));
  }
  p.share = ranks.take_shares(p.batches);
  return p;
}

// What every batch of the stage uses.
struct Loop {
  const Context& c;
  model::NetworkImpl& net;
  torch::optim::Adam& opt;
  const StageSpec& st;
  const Ranks& ranks;
  const StageFiles& f;
  const RunFolder& run;
  std::vector<torch::Tensor> params;
  std::optional<std::pair<int, int>> kill_at;  // MOTIONLAB_TEST_KILL_AT's (epoch, batch) for this stage
};

struct EpochSums {
  StageTimes times;
  Terms terms;
  double loss = 0;
  int counted = 0, skipped = 0;
};

enum class BatchOutcome { kTrained, kSkipped, kDiverged };

// One optimizer step on a batch: forward and loss (st.step), the loss combined over the ranks, backward,
// the gradients summed, the step. kDiverged after writing status.json when the loss is not finite.
BatchOutcome train_batch(const Loop& l, Batch& batch, int epoch, std::size_t bi, std::size_t share, EpochSums& e) {
  const Context& c = l.c;
  const StageSpec& st = l.st;
  const Ranks& ranks = l.ranks;
  torch::optim::Adam& opt = l.opt;
  const auto& kill_at = l.kill_at;
  Terms terms;
  opt.zero_grad();
  std::optional<model::SyncBatchNormScope> sync_bn;
  ranks.open_batch_norm(sync_bn, share);
  torch::Tensor loss = st.step(l.net, batch, epoch, terms, e.times);
  const std::optional<double> value = ranks.batch_loss(loss, share, st.name);
  if (!value) {  // nothing supervises this batch (no valid GT cell): no optimizer step
    ++e.skipped;
    return BatchOutcome::kSkipped;
  }
  if (!std::isfinite(*value)) {
    if (ranks.lead())
      write_status(l.f.dir, {{"state", "diverged"}, {"data_hash", c.hash}, {"stage", st.name}, {"epoch", epoch}, {"batch", bi},
                             {"reason", "non-finite loss (" + std::to_string(*value) + ")"}});
    spdlog::error("{}: {} loss is not finite at epoch {} batch {}: run diverged", l.f.dir.string(), st.name, epoch, bi);
    return BatchOutcome::kDiverged;
  }
  if (kill_at && kill_at->first == epoch && kill_at->second == int(bi)) {
    spdlog::warn("MOTIONLAB_TEST_KILL_AT: killing the process at epoch {} batch {}", epoch, bi);
    std::raise(SIGKILL);
  }
  const auto b0 = std::chrono::steady_clock::now();
  if (loss.requires_grad()) loss.backward();
  sync_bn.reset();
  compat::synchronize(c.device);
  const auto b1 = std::chrono::steady_clock::now();
  ranks.sum_gradients(l.params);
  const auto b2 = std::chrono::steady_clock::now();
  opt.step();
  compat::synchronize(c.device);
  const auto b3 = std::chrono::steady_clock::now();
  e.times.backward += std::chrono::duration<double>(b1 - b0).count();
  e.times.sync += std::chrono::duration<double>(b2 - b1).count();
  e.times.step += std::chrono::duration<double>(b3 - b2).count();
  e.loss += *value;
  ++e.counted;
  for (const auto& [k, v] : terms) e.terms[k] += v;
  return BatchOutcome::kTrained;
}

// Trains the epoch's batches, the next one assembled on a worker while one trains; false when diverged.
// SIGTERM / SIGINT stop it between batches: the last epoch's checkpoint stays, and the same command
// resumes from it (the run folder's lock goes with the process).
bool train_epoch(const Loop& l, const EpochPlan& p, int epoch, double lr, EpochSums& e) {
  const StageSpec& st = l.st;
  const StageFiles& f = l.f;
  std::unique_ptr<Progress> bar;
  if (l.run.progress && l.ranks.lead()) {
    ProgressOptions po;
    po.unit = "batches";
    bar = std::make_unique<Progress>(st.name + " epoch " + std::to_string(epoch) + "/" + std::to_string(st.epochs),
                                     std::int64_t(p.batches.size()), po);
  }
  std::future<Batch> next = std::async(std::launch::async, st.make, p.batches[0], epoch);
  for (std::size_t bi = 0; bi < p.batches.size(); ++bi) {
    if (stop_requested()) {
      next.wait();
      throw_if_stopped(f.dir.string() + ": " + st.name + " epoch " + std::to_string(epoch) + " batch " + std::to_string(bi) +
                       "; the run resumes from its last finished epoch when trained again");
    }
    const auto w0 = std::chrono::steady_clock::now();
    Batch batch = next.get();
    e.times.data += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    if (bi + 1 < p.batches.size()) next = std::async(std::launch::async, st.make, p.batches[bi + 1], epoch);
    const BatchOutcome out = train_batch(l, batch, epoch, bi, p.share[bi], e);
    if (out == BatchOutcome::kDiverged) {
      if (bi + 1 < p.batches.size()) next.wait();
      return false;
    }
    if (bar && out == BatchOutcome::kTrained) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "loss %.4f lr %.2g", e.loss / e.counted, lr);
      bar->set_status(buf);
    }
    if (bar) bar->advance();
  }
  if (bar) bar->finish();
  return true;
}

struct StageTotals {
  StageTimes times;
  std::size_t samples = 0;
  double seconds = 0;
  bool zero_warned = false;  // the zero-motion warning, once until the network leaves zero motion
};

// The end of an epoch: its train.jsonl line, the model selection over the last epochs, the zero-motion
// warning and the checkpoint rotation (rank 0 alone writes).
void end_epoch(const Loop& l, const EpochPlan& p, int epoch, double lr, double secs, const EpochSums& e, Selection& sel,
               StageTotals& tot) {
  const StageSpec& st = l.st;
  const Ranks& ranks = l.ranks;
  const StageFiles& f = l.f;
  model::NetworkImpl& net = l.net;
  Terms means;
  for (const auto& [k, v] : e.terms) means[k] = v / std::max(1, e.counted);
  json line = {{"stage", st.name}, {"epoch", epoch}, {"lr", lr}, {"loss", e.loss / std::max(1, e.counted)},
               {"terms", means.empty() ? json::object() : json(means)}, {"items", p.order.size()}, {"seconds", secs},
               {"samples_per_s", double(p.order.size()) / secs}, {"times", e.times.to_json()}};
  ranks.annotate(line);  // terms and times: rank 0's; loss: the whole batches'
  if (e.skipped > 0) line["skipped_batches"] = e.skipped;
  if (ranks.lead() && st.select && epoch > st.epochs - st.select_last) {
    const double score = st.select(net);
    line["select_score"] = score;
    if (score > sel.best_score) {
      sel.best_score = score, sel.best_epoch = epoch;
      model::save_checkpoint(f.best, net, {{"epoch", epoch}, {"stage", st.name}, {"select_score", score}});
    }
  }
  tot.times.data += e.times.data, tot.times.forward += e.times.forward, tot.times.loss += e.times.loss,
      tot.times.backward += e.times.backward, tot.times.step += e.times.step, tot.times.sync += e.times.sync;
  tot.samples += p.order.size();
  tot.seconds += secs;
  if (!ranks.lead()) return;
  append_line(f.log, line);
  if (const std::string w = zero_motion_warning(l.c.motion_loss, epoch, means); !w.empty()) {
    if (!tot.zero_warned) spdlog::warn("{}: {}", f.dir.string(), w);
    tot.zero_warned = true;
  } else if (tot.zero_warned && means.count("motion_length")) {
    spdlog::info("{}: motion epoch {}: the network left zero motion", f.dir.string(), epoch);
    tot.zero_warned = false;
  }
  // The last checkpoint becomes the previous one before the new one is written: a kill or a full disk at
  // any moment leaves at least one readable checkpoint.
  std::error_code ec;
  if (fs::exists(f.last)) fs::rename(f.last, f.prev, ec);
  model::save_checkpoint(f.last, net, {{"epoch", epoch}, {"stage", st.name}}, &l.opt);
}

}  // namespace

bool run_stage(const Context& c, model::Network net, const StageSpec& st, const RunFolder& run) {
  const Ranks ranks(dist::current());
  const StageFiles f(run.dir, st.name);
  if (ranks.lead()) fs::create_directories(run.dir / "checkpoints");
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(c.cfg.train.lr).betas({0.9, 0.999}).eps(1e-8));
  Selection sel;
  const int start = resume_stage(st, f, *net, opt, sel, ranks.lead());
  ranks.agree_on_start(start, *net, st.name, run.dir);
  if (ranks.lead()) drop_lines_from(f.log, st.name, start);
  const Loop loop{c, *net, opt, st, ranks, f, run, net->parameters(), kill_point(st.name)};
  StageTotals tot;
  for (int epoch = start; epoch <= st.epochs; ++epoch) {
    const double lr = lr_at(c.cfg.train, epoch);
    set_lr(opt, lr);
    net->train();
    const EpochPlan plan = plan_epoch(c, st, epoch, ranks);
    EpochSums sums;
    const auto e0 = std::chrono::steady_clock::now();
    if (!train_epoch(loop, plan, epoch, lr, sums)) return false;
    ranks.check_in_sync(*net, "after " + st.name + " epoch " + std::to_string(epoch));
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
    end_epoch(loop, plan, epoch, lr, secs, sums, sel, tot);
  }
  if (ranks.lead() && st.select && fs::exists(f.best)) {
    const auto best = model::load_checkpoint(f.best, net->name());
    copy_weights(*best.net, *net);
    spdlog::info("{}: {} ends with epoch {} (best validation score {:.4f})", run.dir.string(), st.name, sel.best_epoch, sel.best_score);
  }
  ranks.broadcast(*net);  // the selected weights on every rank
  if (run.summary) {
    (*run.summary)[st.name] = {
        {"epochs", st.epochs}, {"items", st.items},
        {"items_per_epoch", tot.samples / std::size_t(std::max(1, st.epochs - start + 1))},
        {"samples_per_s", tot.seconds > 0 ? double(tot.samples) / tot.seconds : 0.0}, {"seconds", tot.seconds},
        {"times", tot.times.to_json()}};
    ranks.annotate((*run.summary)[st.name]);
  }
  return true;
}

}  // namespace motionlab::train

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

void write_status(const fs::path& dir, const json& status) { write_file_atomic(dir / "status.json", status.dump(2) + "\n"); }

void append_line(const fs::path& p, const json& j) {
  // O_NOFOLLOW: a link planted at the log's name is not followed (docs/reliability.md, hostile input).
  const int fd = ::open(p.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw RuntimeFailure(p.string() + ": cannot open for writing (" + std::strerror(errno) + ")");
  const std::string line = j.dump() + "\n";
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw RuntimeFailure(p.string() + ": write failed (" + why + ")");
    }
    done += std::size_t(n);
  }
  if (::close(fd) != 0) throw RuntimeFailure(p.string() + ": write failed (" + std::strerror(errno) + ")");
}

void copy_weights(model::NetworkImpl& from, model::NetworkImpl& to) {
  torch::NoGradGuard ng;
  auto src = model::state_dict(from);
  auto dst = model::state_dict(to);
  for (std::size_t i = 0; i < dst.size(); ++i) dst[i].second.copy_(src[i].second);
}

void drop_lines_from(const fs::path& log, const std::string& stage, int start) {
  if (!fs::exists(log)) return;
  std::ifstream in(log);
  std::string kept, line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      const json j = json::parse(line);
      if (j.value("stage", "") == stage && j.value("epoch", 0) >= start) continue;
    } catch (const json::exception&) {
      continue;  // a line cut by the kill
    }
    kept += line + "\n";
  }
  write_file_atomic(log, kept);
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
  const bool bounded = loss.penalty.name != "l1" && loss.penalty.name != "l2";
  if (bounded && loss.penalty_warmup_epochs == 0)
    w += "; a bounded penalty (" + loss.penalty.name +
         ") has almost no gradient for metre-long residuals there: loss.penalty_warmup_epochs: 2 starts on L1 "
         "(docs/old-data/findings-40-scenes.md)";
  return w;
}

bool run_stage(const Context& c, model::Network net, const StageSpec& st, const RunFolder& run) {
  dist::Group* g = dist::current();
  const bool lead = !g || g->rank() == 0;  // writes the files
  const fs::path& dir = run.dir;
  const fs::path ckpt = dir / "checkpoints" / (st.name + "_last.pt");
  const fs::path prev_ckpt = dir / "checkpoints" / (st.name + "_prev.pt");
  const fs::path best_ckpt = dir / "checkpoints" / (st.name + "_best.pt");
  if (lead) fs::create_directories(dir / "checkpoints");
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(c.cfg.train.lr).betas({0.9, 0.999}).eps(1e-8));
  int start = 1;
  double best_score = -1;
  int best_epoch = 0;
  // The best-so-far checkpoint first: when it cannot be read, the selection over the last epochs cannot be
  // resumed either, so the stage starts again from its first epoch.
  bool resumable = true;
  if (st.select && fs::exists(best_ckpt)) {
    try {
      const auto best = model::load_checkpoint(best_ckpt, net->name());
      best_score = best.meta.value("select_score", -1.0);
      best_epoch = best.meta.value("epoch", 0);
    } catch (const std::exception& e) {
      set_aside(best_ckpt, e.what(), "starting the stage again");
      resumable = false;
    }
  }
  // The last checkpoint, else the one before it (a last one cut by a full disk or damaged is set aside).
  for (const fs::path& p : {ckpt, prev_ckpt}) {
    if (!resumable) break;
    if (const auto epoch = resume_from(p, *net, opt, p == ckpt ? "trying the previous checkpoint" : "starting the stage again")) {
      start = *epoch + 1;
      if (lead)
        spdlog::info("{}: resuming {} from epoch {}{}", dir.string(), st.name, start, p == prev_ckpt ? " (the previous checkpoint)" : "");
      break;
    }
  }
  if (g) {
    // Every rank read the same checkpoint (or none): the same epoch, weights and optimizer state.
    const auto [lo, hi] = dist::range_across(*g, {double(start)});
    if (lo != hi)
      throw RuntimeFailure(g->who() + ": the ranks resume " + st.name + " from different epochs (" +
                           std::to_string(int(lo[0])) + " to " + std::to_string(int(hi[0])) + "); is " + dir.string() +
                           " on a file system every rank sees?");
    dist::broadcast_module(*g, *net);
  }
  const fs::path log = dir / "train.jsonl";
  if (lead) drop_lines_from(log, st.name, start);
  const auto kill_at = kill_point(st.name);
  const std::vector<torch::Tensor> params = net->parameters();
  StageTimes total;
  std::size_t total_samples = 0;
  double total_s = 0;
  bool zero_warned = false;  // the zero-motion warning, once until the network leaves zero motion
  for (int epoch = start; epoch <= st.epochs; ++epoch) {
    const double lr = lr_at(c.cfg.train, epoch);
    set_lr(opt, lr);
    net->train();
    // The order of the epoch is a function of (seed, epoch): a resumed run sees the same batches.
    std::vector<std::size_t> order(st.items);
    std::iota(order.begin(), order.end(), 0);
    std::mt19937_64 rng(mix(std::uint64_t(c.cfg.seed), std::uint64_t(epoch) + std::uint64_t(st.order_salt)));
    std::shuffle(order.begin(), order.end(), rng);
    if (st.per_epoch > 0 && std::size_t(st.per_epoch) < order.size()) order.resize(std::size_t(st.per_epoch));
    std::vector<std::vector<std::size_t>> batches;
    for (std::size_t i = 0; i < order.size(); i += std::size_t(st.batch_size)) {
      batches.emplace_back(order.begin() + std::ptrdiff_t(i),
                           order.begin() + std::ptrdiff_t(std::min(order.size(), i + std::size_t(st.batch_size))));
    }
    // This rank's share of each batch; a rank left without one (a last batch smaller than the ranks)
    // takes the batch's first item as a stand-in that contributes nothing.
    std::vector<std::size_t> share_of(batches.size(), 0);
    if (g) {
      for (std::size_t bi = 0; bi < batches.size(); ++bi) {
        auto& b = batches[bi];
        const auto [lo, hi] = dist::shard(b.size(), g->rank(), g->world());
        share_of[bi] = hi - lo;
        b = lo == hi ? std::vector<std::size_t>{b.front()} : std::vector<std::size_t>(b.begin() + std::ptrdiff_t(lo), b.begin() + std::ptrdiff_t(hi));
      }
    }
    std::unique_ptr<Progress> bar;
    if (run.progress && lead) {
      ProgressOptions po;
      po.unit = "batches";
      bar = std::make_unique<Progress>(st.name + " epoch " + std::to_string(epoch) + "/" + std::to_string(st.epochs),
                                       std::int64_t(batches.size()), po);
    }
    StageTimes times;
    Terms sums;
    double loss_sum = 0;
    int counted = 0, skipped = 0;
    const auto e0 = std::chrono::steady_clock::now();
    // Prefetch: the next batch is assembled on a worker while this one trains.
    std::future<Batch> next = std::async(std::launch::async, st.make, batches[0], epoch);
    for (std::size_t bi = 0; bi < batches.size(); ++bi) {
      // SIGTERM / SIGINT: stop between batches; the last epoch's checkpoint stays, and the same command
      // resumes from it (the run folder's lock goes with the process).
      if (stop_requested()) {
        next.wait();
        throw_if_stopped(dir.string() + ": " + st.name + " epoch " + std::to_string(epoch) + " batch " + std::to_string(bi) +
                         "; the run resumes from its last finished epoch when trained again");
      }
      const auto w0 = std::chrono::steady_clock::now();
      Batch batch = next.get();
      times.data += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      if (bi + 1 < batches.size()) next = std::async(std::launch::async, st.make, batches[bi + 1], epoch);
      Terms terms;
      opt.zero_grad();
      // Data-parallel: BatchNorm statistics over every rank's share, through forward and backward.
      std::optional<model::SyncBatchNormScope> sync_bn;
      if (g) sync_bn.emplace(dist::sum_across(*g), share_of[bi] > 0);
      torch::Tensor loss = st.step(*net, batch, epoch, terms, times);
      double value = 0;
      if (g) {
        if (!loss.defined()) throw RuntimeFailure(g->who() + ": " + st.name + ": a batch without a loss cannot be trained data-parallel");
        // The batch's loss is the share-weighted mean of the ranks' losses (each a mean over its samples).
        const double mine = share_of[bi] > 0 ? loss.item<double>() : 0.0;
        std::vector<torch::Tensor> agg{torch::tensor({double(share_of[bi]), mine * double(share_of[bi]),
                                                      std::isfinite(mine) ? 0.0 : 1.0}, torch::kFloat64)};
        g->sum(agg);
        const double n = agg[0][0].item<double>();
        value = agg[0][2].item<double>() > 0 ? std::nan("") : agg[0][1].item<double>() / n;
        loss = loss * (double(share_of[bi]) / n);
      } else if (!loss.defined()) {  // nothing supervises this batch (no valid GT cell): no optimizer step
        ++skipped;
        if (bar) bar->advance();
        continue;
      } else {
        value = loss.item<double>();
      }
      if (!std::isfinite(value)) {
        if (bi + 1 < batches.size()) next.wait();
        if (lead)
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
      sync_bn.reset();
      compat::synchronize(c.device);
      const auto b1 = std::chrono::steady_clock::now();
      if (g) dist::sum_gradients(*g, params);
      const auto b2 = std::chrono::steady_clock::now();
      opt.step();
      compat::synchronize(c.device);
      const auto b3 = std::chrono::steady_clock::now();
      times.backward += std::chrono::duration<double>(b1 - b0).count();
      times.sync += std::chrono::duration<double>(b2 - b1).count();
      times.step += std::chrono::duration<double>(b3 - b2).count();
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
    if (g) dist::check_in_sync(*g, *net, "after " + st.name + " epoch " + std::to_string(epoch));
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
    Terms means;
    for (const auto& [k, v] : sums) means[k] = v / std::max(1, counted);
    const json terms = means.empty() ? json::object() : json(means);
    json line = {{"stage", st.name}, {"epoch", epoch}, {"lr", lr}, {"loss", loss_sum / std::max(1, counted)},
                 {"terms", terms}, {"items", order.size()}, {"seconds", secs}, {"samples_per_s", double(order.size()) / secs},
                 {"times", times.to_json()}};
    if (g) line["ranks"] = g->world();  // terms and times: rank 0's; loss: the whole batches'
    if (skipped > 0) line["skipped_batches"] = skipped;
    if (lead && st.select && epoch > st.epochs - st.select_last) {
      const double score = st.select(*net);
      line["select_score"] = score;
      if (score > best_score) {
        best_score = score, best_epoch = epoch;
        model::save_checkpoint(best_ckpt, *net, {{"epoch", epoch}, {"stage", st.name}, {"select_score", score}});
      }
    }
    total.data += times.data, total.forward += times.forward, total.loss += times.loss, total.backward += times.backward,
        total.step += times.step, total.sync += times.sync;
    total_samples += order.size();
    total_s += secs;
    if (!lead) continue;
    append_line(log, line);
    if (const std::string w = zero_motion_warning(c.motion_loss, epoch, means); !w.empty()) {
      if (!zero_warned) spdlog::warn("{}: {}", dir.string(), w);
      zero_warned = true;
    } else if (zero_warned && means.count("motion_length")) {
      spdlog::info("{}: motion epoch {}: the network left zero motion", dir.string(), epoch);
      zero_warned = false;
    }
    // The last checkpoint becomes the previous one before the new one is written: a kill or a full disk
    // at any moment leaves at least one readable checkpoint.
    std::error_code ec;
    if (fs::exists(ckpt)) fs::rename(ckpt, prev_ckpt, ec);
    model::save_checkpoint(ckpt, *net, {{"epoch", epoch}, {"stage", st.name}}, &opt);
  }
  if (lead && st.select && fs::exists(best_ckpt)) {
    const auto best = model::load_checkpoint(best_ckpt, net->name());
    copy_weights(*best.net, *net);
    spdlog::info("{}: {} ends with epoch {} (best validation score {:.4f})", dir.string(), st.name, best_epoch, best_score);
  }
  if (g) dist::broadcast_module(*g, *net);  // the selected weights on every rank
  if (run.summary) {
    (*run.summary)[st.name] = {
        {"epochs", st.epochs}, {"items", st.items},
        {"items_per_epoch", total_samples / std::size_t(std::max(1, st.epochs - start + 1))},
        {"samples_per_s", total_s > 0 ? double(total_samples) / total_s : 0.0}, {"seconds", total_s},
        {"times", total.to_json()}};
    if (g) (*run.summary)[st.name]["ranks"] = g->world();
  }
  return true;
}

}  // namespace motionlab::train

// `train --nproc N` (Gloo, CPU) on the tiny synthetic dataset: the ranks end with identical parameters and
// train what one process trains on the same global batch; a rank killed mid-run stops the others with one
// error line and the run resumes; a rank whose master never answers times out with one error line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/fs.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<std::string> tiny(const TempDir& d, const std::string& runs, std::vector<std::string> extra = {}) {
  std::vector<std::string> a{"train", (source_dir() / "experiments/tiny/selfmotion_ng.yaml").string(),
                             "data.dataset=" + synth_fixture().string(), "runtime.cache_dir=" + (d / "cache").string(),
                             "runtime.runs_dir=" + (d / runs).string(), "runtime.threads=2"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

void prepare(const TempDir& d) {
  const auto r = prepare_tiny_cache(d / "cache");
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

// Runs motionlab with extra environment variables.
ProcessResult run_with_env(const std::vector<std::string>& env, const std::vector<std::string>& args) {
  std::vector<std::string> argv{"env"};
  argv.insert(argv.end(), env.begin(), env.end());
  argv.push_back(MOTIONLAB_BIN);
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv);
}

fs::path only_run(const fs::path& runs) {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(runs)) v.push_back(e.path());
  EXPECT_EQ(v.size(), 1u);
  return v.empty() ? fs::path() : v[0];
}

std::vector<float> floats(const fs::path& p) {
  const std::string b = read_file(p);
  std::vector<float> v(b.size() / sizeof(float));
  std::memcpy(v.data(), b.data(), v.size() * sizeof(float));
  return v;
}

std::vector<json> lines(const fs::path& p) {
  std::vector<json> out;
  std::istringstream in(read_file(p));
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) out.push_back(json::parse(l));
  return out;
}

int error_lines(const std::string& err) {
  int n = 0;
  std::istringstream in(err);
  for (std::string l; std::getline(in, l);) n += l.rfind("error:", 0) == 0;
  return n;
}

}  // namespace

// One optimizer step of the whole batch: 2 ranks with one sample each against one process with both.
// Synchronised BatchNorm and share-weighted losses make the gradients equal up to float summation order;
// Adam turns that order noise into a +-lr step only where a gradient is zero up to rounding (the biases of
// the convolutions before a BatchNorm, which the BatchNorm cancels): so every weight agrees to 1e-6 but
// those, which differ by at most 2 lr.
TEST(CliTrainDdp, OneStepOfTwoRanksIsTheOneProcessStep) {
  TempDir d;
  prepare(d);
  const std::vector<std::string> one_batch{"train.epochs=1", "train.samples_per_epoch=2"};
  auto r = run_with_env({"MOTIONLAB_TEST_DUMP_WEIGHTS=" + (d / "w1").string()}, tiny(d, "runs1", one_batch));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto ext = one_batch;
  ext.insert(ext.begin(), "--nproc");
  ext.insert(ext.begin() + 1, "2");
  r = run_with_env({"MOTIONLAB_TEST_DUMP_WEIGHTS=" + (d / "w2").string()}, tiny(d, "runs2", ext));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto a = floats(d / "w1/rank0.f32"), b = floats(d / "w2/rank0.f32"), c = floats(d / "w2/rank1.f32");
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 100000u);
  EXPECT_TRUE(b == c) << "the two ranks end with different parameters";
  std::size_t off = 0;
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double e = std::abs(double(a[i]) - double(b[i]));
    worst = std::max(worst, e);
    off += e > 1e-6;
  }
  EXPECT_LT(double(off), 0.01 * double(a.size())) << off << " weights differ by more than 1e-6";
  EXPECT_LE(worst, 2 * 0.001 + 1e-6);
  const auto l1 = lines(only_run(d / "runs1") / "train.jsonl"), l2 = lines(only_run(d / "runs2") / "train.jsonl");
  ASSERT_EQ(l1.size(), 1u);
  ASSERT_EQ(l2.size(), 1u);
  EXPECT_NEAR(l2[0]["loss"].get<double>(), l1[0]["loss"].get<double>(), 1e-5 * l1[0]["loss"].get<double>());
}

// Two epochs: the loss curve and the metrics follow the one-process run. The tolerance (3 % on the loss,
// 2 % on the metrics) covers the rounding-level differences above as they grow through Adam and the
// Chamfer terms' nearest-neighbour choices. Measured on the 5 training samples (batches of 2, 2 and 1: the
// last one leaves rank 1 a stand-in): 0.005 % and 2.1 % on the two epochs' losses; with 4 samples (even
// batches) 0.006 % and 0.4 %; one step of a 1-sample batch agrees as one of 2 does (about 750 weights
// off by more than 1e-5, all of them within 2 lr: the biases the test above describes).
TEST(CliTrainDdp, TwoRanksTrainWhatOneProcessTrains) {
  TempDir d;
  prepare(d);
  auto r = run_motionlab(tiny(d, "runs1"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_with_env({"MOTIONLAB_TEST_DUMP_WEIGHTS=" + (d / "w").string()}, tiny(d, "runs2", {"--nproc", "2"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("test:"), std::string::npos) << r.out;  // rank 0 reports, once
  EXPECT_EQ(r.out.find("test:"), r.out.rfind("test:")) << r.out;
  EXPECT_EQ(read_file(d / "w/rank0.f32"), read_file(d / "w/rank1.f32"));
  const auto run1 = only_run(d / "runs1"), run2 = only_run(d / "runs2");
  EXPECT_EQ(run1.filename(), run2.filename()) << "the rank count is not part of the run id";
  const auto l1 = lines(run1 / "train.jsonl"), l2 = lines(run2 / "train.jsonl");
  ASSERT_EQ(l1.size(), 2u);
  ASSERT_EQ(l2.size(), 2u);
  for (std::size_t e = 0; e < 2; ++e) {
    EXPECT_NEAR(l2[e]["loss"].get<double>(), l1[e]["loss"].get<double>(), 0.03 * l1[e]["loss"].get<double>()) << e;
    EXPECT_EQ(l2[e]["ranks"], 2);
    EXPECT_EQ(l2[e]["items"], l1[e]["items"]);
    EXPECT_TRUE(l2[e]["times"].contains("gradient_sum_s"));
  }
  const auto m1 = json::parse(read_file(run1 / "metrics.json")), m2 = json::parse(read_file(run2 / "metrics.json"));
  EXPECT_EQ(m2["training"]["ranks"], 2);
  for (const char* g : {"static", "fast"}) {
    const double x = m1[g]["mean"].get<double>(), y = m2[g]["mean"].get<double>();
    EXPECT_NEAR(y, x, 0.02 * x + 1e-6) << g;
    EXPECT_EQ(m1[g]["count"], m2[g]["count"]) << g;
  }
}

// A rank killed mid-run: the launcher names it in one line, the others stop (no hang), nothing is
// reported as done; the next `train --nproc 2` resumes from the last checkpoint and ends as an
// uninterrupted 2-rank run does.
TEST(CliTrainDdp, AKilledRankStopsTheOthersWithOneErrorAndTheRunResumes) {
  TempDir d;
  prepare(d);
  const std::vector<std::string> ddp{"--nproc", "2", "train.epochs=3", "train.milestones=[2]"};
  auto full = run_motionlab(tiny(d, "full", ddp));
  ASSERT_EQ(full.exit_code, 0) << full.err;
  const auto killed = run_with_env({"MOTIONLAB_TEST_KILL_AT=motion:3:1", "MOTIONLAB_TEST_KILL_RANK=1"}, tiny(d, "runs", ddp));
  EXPECT_EQ(killed.exit_code, 1) << killed.err;
  EXPECT_EQ(error_lines(killed.err), 1) << killed.err;
  EXPECT_NE(killed.err.find("rank 1 was killed by signal 9"), std::string::npos) << killed.err;
  const fs::path run = only_run(d / "runs");
  EXPECT_FALSE(fs::exists(run / "metrics.json"));
  EXPECT_EQ(json::parse(read_file(run / "status.json"))["state"], "running");
  const auto resumed = run_motionlab(tiny(d, "runs", ddp));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("resuming motion from epoch 3"), std::string::npos) << resumed.err;
  const auto ma = json::parse(read_file(only_run(d / "full") / "metrics.json"));
  const auto mb = json::parse(read_file(run / "metrics.json"));
  for (const char* g : {"static", "slow", "fast"}) EXPECT_EQ(ma[g], mb[g]) << g;
}

// A rank whose rendezvous never answers (no rank 0 at MASTER_ADDR:MASTER_PORT) stops after --dist-timeout
// with one line naming the address, and writes nothing.
TEST(CliTrainDdp, AnUnreachableMasterTimesOutWithOneError) {
  TempDir d;
  const auto r = run_with_env({"RANK=1", "WORLD_SIZE=2", "MASTER_ADDR=127.0.0.1", "MASTER_PORT=9"},
                              tiny(d, "runs", {"--dist-timeout", "2"}));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find("rank 1 of 2: no rendezvous at 127.0.0.1:9 within 2 s"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "runs"));
}

TEST(CliTrainDdp, BadRankEnvironmentIsRefused) {
  TempDir d;
  auto r = run_with_env({"RANK=one", "WORLD_SIZE=2", "MASTER_ADDR=127.0.0.1", "MASTER_PORT=29500"}, tiny(d, "runs"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("environment: RANK=one is not an integer"), std::string::npos) << r.err;
  r = run_with_env({"RANK=0", "WORLD_SIZE=2", "MASTER_PORT=29500"}, tiny(d, "runs"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("MASTER_ADDR is not set"), std::string::npos) << r.err;
  r = run_with_env({"RANK=0", "WORLD_SIZE=2", "MASTER_ADDR=127.0.0.1", "MASTER_PORT=29500"}, tiny(d, "runs", {"--nproc", "2"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--nproc: this process already is rank 0 of 2"), std::string::npos) << r.err;
  // A backend this build lacks (this CPU build: NCCL) is refused before any rank starts.
  r = run_motionlab(tiny(d, "runs", {"--nproc", "2", "--dist-backend", "nccl"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find("--dist-backend nccl: this motionlab was built without NCCL"), std::string::npos) << r.err;
  r = run_motionlab(tiny(d, "runs", {"--nproc", "2", "--dist-backend", "mpi"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--dist-backend"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "runs"));
}

// `sweep run --ranks-per-job 2` trains each run with `train --nproc 2` (what `sweep submit --gpus-per-job 2`
// asks of its workers).
TEST(CliTrainDdp, ASweepTrainsItsRunsDataParallel) {
  TempDir d;
  prepare(d);
  d.write("one.yaml", "name: one\nbase: " + (source_dir() / "experiments/tiny/selfmotion_ng.yaml").string() +
                          "\noverrides:\n  data.dataset: " + synth_fixture().string() + "\n  runtime.cache_dir: " +
                          (d / "cache").string() + "\n  runtime.runs_dir: " + (d / "runs").string() +
                          "\naxes:\n  - variants:\n      - {label: L2, set: {loss.preset: chamfer_l2}}\n");
  const auto r = run_motionlab({"sweep", "run", (d / "one.yaml").string(), "--db", (d / "r.sqlite").string(),
                                "--threads-per-job", "2", "--ranks-per-job", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto m = json::parse(read_file(only_run(d / "runs") / "metrics.json"));
  EXPECT_EQ(m["training"]["ranks"], 2);
}

// `motionlab train` / `eval RUN_DIR` end to end on the tiny synthetic dataset: every method trains and is
// evaluated; a run killed mid-training resumes and ends with the metrics of an uninterrupted run; bad
// configs and caches are refused before any training.
#include <gtest/gtest.h>
#include <unistd.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/fs.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;
namespace fs = std::filesystem;

namespace {

std::string experiment(const std::string& method) {
  return (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny" / (method + ".yaml")).string();
}

// Overrides that point a tiny experiment at the shared synthetic fixture and the temp folder.
std::vector<std::string> tiny_args(const TempDir& d, const std::string& method, std::vector<std::string> extra = {}) {
  std::vector<std::string> a{"train", experiment(method), "data.dataset=" + synth_fixture().string(),
                             "runtime.cache_dir=" + (d / "cache").string(), "runtime.runs_dir=" + (d / "runs").string(),
                             "runtime.threads=2"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

void prepare(const TempDir& d) {
  const auto r = prepare_tiny_cache(d / "cache");
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

fs::path only_run(const TempDir& d) {
  std::vector<fs::path> runs;
  for (const auto& e : fs::directory_iterator(d / "runs")) runs.push_back(e.path());
  EXPECT_EQ(runs.size(), 1u);
  return runs.empty() ? fs::path() : runs[0];
}

void expect_metrics(const fs::path& run, bool accuracy) {
  const auto m = nlohmann::json::parse(read_file(run / "metrics.json"));
  for (const char* g : {"static", "slow", "fast", "static_far"}) {
    ASSERT_TRUE(m.contains(g)) << g;
    const double mean = m[g]["mean"].get<double>();
    EXPECT_TRUE(std::isfinite(mean) && mean >= 0) << g << ": " << mean;
    if (m[g]["count"].get<int>() == 0) {
      EXPECT_EQ(mean, 0.0) << g << ": a group without cells has no error";
    }
  }
  EXPECT_GT(m["static"]["count"].get<int>(), 100);
  EXPECT_GT(m["slow"]["count"].get<int>() + m["fast"]["count"].get<int>(), 0) << "the tiny test split has moving cells";
  EXPECT_LE(m["static_far"]["count"].get<int>(), m["static"]["count"].get<int>());
  EXPECT_EQ(m.contains("bg_acc"), accuracy);
  EXPECT_TRUE(m.contains("val"));
  EXPECT_EQ(nlohmann::json::parse(read_file(run / "status.json"))["state"], "done");
  EXPECT_TRUE(fs::exists(run / "train.jsonl"));
  EXPECT_TRUE(fs::exists(run / "config.yaml"));
}

void train_method(const std::string& method, bool accuracy, const std::function<void(const TempDir&, const fs::path&)>& more = {}) {
  TempDir d;
  prepare(d);
  const auto r = run_motionlab(tiny_args(d, method));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("test:"), std::string::npos);
  expect_metrics(only_run(d), accuracy);
  if (more) more(d, only_run(d));
}

// `eval RUN_DIR --export DIR` writes the protocol's inputs; `eval metrics` on them gives the run's metrics.
void expect_export_round_trip(const TempDir& d, const fs::path& run, bool head) {
  const auto m = nlohmann::json::parse(read_file(run / "metrics.json"));
  const auto e = run_motionlab({"eval", run.string(), "--export", (d / "exp").string(), "--threads", "2"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(fs::exists(d / "exp/eval_fgbg_logits.npy"), head);
  const auto names = nlohmann::json::parse(read_file(d / "exp/eval_samples.json"));
  EXPECT_EQ(names["split"], "test");
  EXPECT_EQ(names["samples"].size(), m["samples"].get<std::size_t>());
  const auto s = run_motionlab({"eval", "metrics", "--inputs", (d / "exp").string(), "--out", (d / "again.json").string()});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto again = nlohmann::json::parse(read_file(d / "again.json"));
  for (const char* g : {"static", "slow", "fast"}) EXPECT_EQ(again[g], m[g]) << g;
  EXPECT_EQ(again.contains("bg_acc"), head);
  if (head) {
    EXPECT_EQ(again["bg_acc"], m["bg_acc"]);
  }
  EXPECT_EQ(again["diagnostics"], m["diagnostics"]);
  // A folder that is there already is refused whole; a subset leaves the run's metrics as they were.
  const auto twice = run_motionlab({"eval", run.string(), "--export", (d / "exp").string()});
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.err.find("not empty"), std::string::npos) << twice.err;
  const std::string full = read_file(run / "metrics.json");
  const auto sub = run_motionlab({"eval", run.string(), "--export", (d / "sub").string(), "--samples", "2"});
  ASSERT_EQ(sub.exit_code, 0) << sub.err;
  EXPECT_EQ(nlohmann::json::parse(read_file(d / "sub/eval_samples.json"))["samples"].size(), 2u);
  EXPECT_TRUE(nlohmann::json::parse(read_file(d / "sub/metrics.json"))["subset_of_split"].get<bool>());
  EXPECT_EQ(read_file(run / "metrics.json"), full);
  EXPECT_EQ(run_motionlab({"eval", run.string(), "--samples", "2"}).exit_code, 2);
  for (const auto& f : fs::directory_iterator(d.path())) EXPECT_EQ(f.path().filename().string().find(".partial"), std::string::npos);
}

}  // namespace

TEST(CliTrain, WeakMotionFbTrainsBothStagesAndEvaluates) {
  TempDir d;
  prepare(d);
  const auto r = run_motionlab(tiny_args(d, "weakmotion_fb", {"train.stage1_epochs=3"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto run = only_run(d);
  expect_metrics(run, true);
  EXPECT_TRUE(fs::exists(run / "checkpoints/presegnet_last.pt"));
  EXPECT_NE(read_file(run / "train.jsonl").find("\"stage\":\"presegnet\""), std::string::npos);
  // PreSegNet model selection (spec Q23): every stage-1 epoch is scored on val; the best one is kept.
  int best_epoch = 0;
  double best = -1;
  std::istringstream lines(read_file(run / "train.jsonl"));
  for (std::string line; std::getline(lines, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j["stage"] != "presegnet") continue;
    ASSERT_TRUE(j.contains("select_score")) << line;
    if (j["select_score"].get<double>() > best) best = j["select_score"].get<double>(), best_epoch = j["epoch"].get<int>();
  }
  EXPECT_GE(best, 0.0);
  EXPECT_TRUE(fs::exists(run / "checkpoints/presegnet_best.pt"));
  const auto summary = nlohmann::json::parse(read_file(run / "metrics.json"))["training"]["presegnet"];
  EXPECT_EQ(summary["selected_epoch"].get<int>(), best_epoch);
  EXPECT_DOUBLE_EQ(summary["select_score"].get<double>(), best);
  // Table 8: the selected network's own accuracy on val, the two parts of its selection score.
  const auto& acc = summary["val"];
  for (const char* k : {"bg_acc", "fg_acc", "overall_acc"}) {
    EXPECT_GE(acc[k].get<double>(), 0.0) << k;
    EXPECT_LE(acc[k].get<double>(), 1.0) << k;
  }
  EXPECT_NEAR(acc["fg_acc"].get<double>() + acc["overall_acc"].get<double>(), best, 1e-12);
  // The motion-field figure data of the test sample with the most moving cells.
  const auto fig = nlohmann::json::parse(read_file(run / "bev_figure.json"));
  EXPECT_GT(fig["cells"].size(), 100u);
  EXPECT_EQ(fig["method"], "weakmotion_fb");
  // eval RUN_DIR reproduces the test metrics of the run.
  const auto before = nlohmann::json::parse(read_file(run / "metrics.json"));
  const auto e = run_motionlab({"eval", run.string(), "--split", "test", "--threads", "2"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto after = nlohmann::json::parse(read_file(run / "metrics.json"));
  EXPECT_EQ(after["static"], before["static"]);
  EXPECT_EQ(after["fast"], before["fast"]);
  EXPECT_EQ(after["bg_acc"], before["bg_acc"]);
  // What training wrote besides the test metrics survives, and --split val lands under "val".
  EXPECT_EQ(after["training"], before["training"]);
  EXPECT_EQ(after["train_seconds"], before["train_seconds"]);
  const auto v = run_motionlab({"eval", run.string(), "--split", "val", "--threads", "2"});
  ASSERT_EQ(v.exit_code, 0) << v.err;
  const auto with_val = nlohmann::json::parse(read_file(run / "metrics.json"));
  EXPECT_EQ(with_val["val"]["static"], before["val"]["static"]);
  EXPECT_EQ(with_val["static"], before["static"]);
}

// Runs of a loss ablation at one seed share stage 1: the second run loads the PreSegNet the first recorded
// (the same bytes), and its motion stage then trains exactly as with a PreSegNet of its own.
TEST(CliTrain, PreSegNetIsReusedByARunWithTheSameStageOne) {
  TempDir d;
  prepare(d);
  auto runs_of = [&d](const std::string& name) { return "runtime.runs_dir=" + (d / name).string(); };
  auto the_run = [&d](const std::string& name) { return fs::directory_iterator(d / name)->path(); };
  auto presegnet_lines = [](const fs::path& run) {
    std::vector<nlohmann::json> out;
    std::istringstream lines(read_file(run / "train.jsonl"));
    for (std::string line; std::getline(lines, line);) {
      auto j = nlohmann::json::parse(line);
      if (j["stage"] == "presegnet") out.push_back(j);
    }
    return out;
  };
  const std::vector<std::string> s1 = {"train.stage1_epochs=3", "train.epochs=2"};
  auto args = [&](const std::string& runs, std::vector<std::string> more) {
    auto a = tiny_args(d, "weakmotion_fb", s1);
    a.push_back(runs_of(runs));  // the last runtime.runs_dir wins
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  const auto a = run_motionlab(args("a", {"loss.preset=rccd_smooth"}));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.err.find("PreSegNet reused"), std::string::npos) << a.err;
  std::vector<fs::path> records;
  for (const auto& e : fs::directory_iterator(d / "cache/stage1")) records.push_back(e.path());
  ASSERT_EQ(records.size(), 1u);
  // Another loss (Table 6 (d)) and another motion network: the same stage 1, taken from run a.
  const auto b = run_motionlab(args("b", {"loss.preset=chamfer_gm", "model.name=selfmotionnet"}));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE(b.err.find("PreSegNet reused from run"), std::string::npos) << b.err;
  const fs::path ra = the_run("a"), rb = the_run("b");
  EXPECT_EQ(read_file(rb / "checkpoints/presegnet_best.pt"), read_file(ra / "checkpoints/presegnet_best.pt"));
  EXPECT_FALSE(fs::exists(rb / "checkpoints/presegnet_last.pt"));  // nothing trained
  const auto la = presegnet_lines(ra), lb = presegnet_lines(rb);
  ASSERT_EQ(la.size(), 3u);
  ASSERT_EQ(lb.size(), 3u);
  for (std::size_t i = 0; i < la.size(); ++i) {
    EXPECT_EQ(lb[i]["reused_from"], ra.filename().string());
    EXPECT_EQ(lb[i]["select_score"], la[i]["select_score"]);
  }
  const auto ma = nlohmann::json::parse(read_file(ra / "metrics.json"));
  const auto mb = nlohmann::json::parse(read_file(rb / "metrics.json"));
  EXPECT_EQ(mb["training"]["presegnet"]["val"], ma["training"]["presegnet"]["val"]);
  EXPECT_EQ(mb["training"]["presegnet"]["reused_from"], ra.filename().string());
  // The same run with its own stage 1 (reuse off) ends with the same metrics, bit for bit.
  const auto c = run_motionlab(args("c", {"loss.preset=chamfer_gm", "model.name=selfmotionnet", "runtime.reuse_presegnet=false"}));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(c.err.find("PreSegNet reused"), std::string::npos) << c.err;
  const fs::path rc = the_run("c");
  EXPECT_EQ(rc.filename(), rb.filename());  // a runtime key: the same run id
  const auto mc = nlohmann::json::parse(read_file(rc / "metrics.json"));
  for (const char* g : {"static", "slow", "fast"}) EXPECT_EQ(mc[g], mb[g]) << g;
  EXPECT_EQ(mc["training"]["presegnet"]["val"], mb["training"]["presegnet"]["val"]);
  // The CVPR WeakMotion trains the same PreSegNet.
  const auto cvpr = run_motionlab(args("g", {"method=weakmotion_cvpr", "loss.preset=ccd_cvpr"}));
  ASSERT_EQ(cvpr.exit_code, 0) << cvpr.err;
  EXPECT_NE(cvpr.err.find("PreSegNet reused from run " + ra.filename().string().substr(0, 12)), std::string::npos) << cvpr.err;
  // Another seed, or another stage-1 key, is another stage 1. Its recording clears the folder a recorder
  // killed before its rename left (its pid gone).
  const pid_t gone = ::fork();
  if (gone == 0) ::_exit(0);
  ::waitpid(gone, nullptr, 0);
  const fs::path stale = d / "cache/stage1" / ("0123abcd.tmp-" + std::to_string(gone));
  d.write("cache/stage1/" + stale.filename().string() + "/stage1.json", "{\"half\":");
  const auto e = run_motionlab(args("e", {"train.stage1_batch_size=3"}));
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(e.err.find("PreSegNet reused"), std::string::npos) << e.err;
  EXPECT_FALSE(fs::exists(stale));
  auto records_now = [&d] {
    std::size_t n = 0;
    for (const auto& x : fs::directory_iterator(d / "cache/stage1")) n += !x.path().filename().string().empty();
    return n;
  };
  EXPECT_EQ(records_now(), 2u);
  // A stage 1 resumed from a killed attempt (which may have been another build) trains on, but is not recorded.
  setenv("MOTIONLAB_TEST_KILL_AT", "presegnet:2:0", 1);
  const auto killed = run_motionlab(args("f", {"train.stage1_batch_size=5"}));
  unsetenv("MOTIONLAB_TEST_KILL_AT");
  EXPECT_NE(killed.exit_code, 0);
  const auto resumed = run_motionlab(args("f", {"train.stage1_batch_size=5"}));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("resuming presegnet from epoch 2"), std::string::npos) << resumed.err;
  EXPECT_EQ(records_now(), 2u);
}

TEST(CliTrain, WeakMotionFbWithFullLabelsSkipsPreSegNet) {
  TempDir d;
  prepare(d);
  const auto r = run_motionlab(tiny_args(d, "weakmotion_fb", {"data.annotation_ratio=1.0", "train.samples_per_epoch=2"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto run = only_run(d);
  EXPECT_FALSE(fs::exists(run / "checkpoints/presegnet_last.pt"));
  // train.samples_per_epoch: each epoch trains on a subset of that size, drawn afresh from the whole split.
  const auto summary = nlohmann::json::parse(read_file(run / "metrics.json"))["training"]["motion"];
  EXPECT_GT(summary["items"].get<int>(), 2);
  EXPECT_EQ(summary["items_per_epoch"].get<int>(), 2);
  std::istringstream lines(read_file(run / "train.jsonl"));
  int epochs = 0;
  for (std::string line; std::getline(lines, line); ++epochs) EXPECT_EQ(nlohmann::json::parse(line)["items"], 2) << line;
  EXPECT_EQ(epochs, 2);
}

TEST(CliTrain, WeakMotionNgTrains) { train_method("weakmotion_ng", true); }
TEST(CliTrain, SelfMotionNgTrains) {
  train_method("selfmotion_ng", false, [](const TempDir& d, const fs::path& run) { expect_export_round_trip(d, run, false); });
}
TEST(CliTrain, RawPointsTrains) {
  train_method("raw_points", true, [](const TempDir& d, const fs::path& run) { expect_export_round_trip(d, run, true); });
}
TEST(CliTrain, WeakMotionCvprTrains) { train_method("weakmotion_cvpr", true); }

// The fully supervised MotionNet: one motion stage on GT motion, category and state; its terms are logged,
// it is evaluated by the same protocol (its class head gives the FG/BG accuracy) and its export round-trips.
TEST(CliTrain, MotionNetTrainsOnGtAndEvaluates) {
  train_method("motionnet", true, [](const TempDir& d, const fs::path& run) {
    std::istringstream lines(read_file(run / "train.jsonl"));
    int epochs = 0;
    for (std::string line; std::getline(lines, line); ++epochs) {
      const auto j = nlohmann::json::parse(line);
      EXPECT_EQ(j["stage"], "motion");
      for (const char* t : {"disp", "cls", "state"}) EXPECT_TRUE(j["terms"].contains(t)) << line;
    }
    EXPECT_EQ(epochs, 2);
    EXPECT_FALSE(fs::exists(run / "checkpoints/presegnet_last.pt"));
    expect_export_round_trip(d, run, true);
  });
}

// A loss that no preset names (the options as config keys) trains, and its run records the options.
TEST(CliTrain, ALossVariantThatIsNoPresetTrains) {
  TempDir d;
  prepare(d);
  const auto r = run_motionlab(tiny_args(d, "selfmotion_ng", {"loss.penalty.name=barron", "loss.penalty.alpha=0",
                                                               "loss.past_term=false", "loss.reweight=false"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto run = only_run(d);
  expect_metrics(run, false);
  const auto cfg = nlohmann::json::parse(read_file(run / "config.json"));
  EXPECT_FALSE(cfg["canonical"]["loss"].contains("preset"));
  EXPECT_EQ(cfg["canonical"]["loss"]["options"]["penalty"]["name"], "barron");
  EXPECT_EQ(cfg["full"]["loss"]["past_term"], false);
  // Its loss has no past term: train.jsonl has no chamfer_past.
  EXPECT_EQ(read_file(run / "train.jsonl").find("chamfer_past"), std::string::npos);
}

// runtime.cpu_isa caps the ISA oneDNN and ATen use: a run pinned to AVX records "/ avx" as its CPU kind
// (so the claims tell it from runs at the CPU's best); a level the CPU lacks is one error line and no run.
TEST(CliTrain, CpuIsaPinIsAppliedAndRecorded) {
  TempDir d;
  prepare(d);
  auto r = run_motionlab(tiny_args(d, "selfmotion_ng", {"runtime.cpu_isa=avx"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto run = only_run(d);
  const auto st = nlohmann::json::parse(read_file(run / "status.json"));
  EXPECT_EQ(st["provenance"]["cpu"]["onednn_isa"], "avx") << st.dump();
  const std::string kind = st["provenance"]["cpu"]["kind"];
  EXPECT_EQ(kind.substr(kind.size() - 6), " / avx") << kind;
  const std::string flags = read_file("/proc/cpuinfo");
  if (flags.find(" amx_bf16") != std::string::npos) GTEST_SKIP() << "this CPU has AMX: no level above it to refuse";
  r = run_motionlab(tiny_args(d, "selfmotion_ng", {"runtime.cpu_isa=avx512_core_amx", "runtime.runs_dir=" + (d / "refused").string()}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("runtime.cpu_isa: avx512_core_amx is above what this CPU offers"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "refused")) << "a refused run leaves no folder";
}

TEST(CliTrain, Bf16PrecisionTrainsEveryStageInItsOwnRun) {
  TempDir d;
  prepare(d);
  const std::vector<std::string> extra{"train.stage1_epochs=2", "train.epochs=2", "train.milestones=[1]"};
  auto bf16 = extra;
  bf16.push_back("train.precision=bf16");
  auto r = run_motionlab(tiny_args(d, "weakmotion_fb", bf16));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // On a CPU without bf16 in hardware, one warning line names the CPU and the slowdown; on one with it, none.
  const std::string flags = read_file("/proc/cpuinfo");
  const bool native = flags.find(" avx512_bf16") != std::string::npos || flags.find(" amx_bf16") != std::string::npos;
  const auto warned = r.err.find("train.precision: bf16 on ");
  EXPECT_EQ(warned != std::string::npos, !native) << r.err;
  if (warned != std::string::npos) {
    EXPECT_NE(r.err.find("slower per training step than fp32", warned), std::string::npos) << r.err;
  }
  const auto run = only_run(d);
  expect_metrics(run, true);
  // The run's provenance names the CPU it ran on.
  const auto status = nlohmann::json::parse(read_file(run / "status.json"));
  EXPECT_NE(status["provenance"]["cpu"].value("kind", ""), "") << status.dump();
  EXPECT_NE(read_file(run / "config.yaml").find("precision: \"bf16\""), std::string::npos);
  std::istringstream lines(read_file(run / "train.jsonl"));
  int n = 0;
  for (std::string line; std::getline(lines, line); ++n) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_TRUE(std::isfinite(j["loss"].get<double>())) << line;
  }
  EXPECT_EQ(n, 4);  // 2 PreSegNet + 2 motion epochs
  // The precision changes what is computed: the fp32 run of the same config is another run.
  r = run_motionlab(tiny_args(d, "weakmotion_fb", extra));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(std::distance(fs::directory_iterator(d / "runs"), fs::directory_iterator()), 2);
  r = run_motionlab(tiny_args(d, "weakmotion_fb", {"train.precision=fp16"}));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("train.precision"), std::string::npos) << r.err;
}

// runtime.device=cuda: trains and evaluates on a GPU; without one, one error line naming the key and
// nothing written (then the test says it skipped the GPU half).
TEST(CliTrain, RuntimeDeviceCudaTrainsOnAGpuOrSaysThereIsNone) {
  TempDir d;
  prepare(d);
  const auto r = run_motionlab(tiny_args(d, "selfmotion_ng", {"runtime.device=cuda"}));
  if (r.err.find("sees no CUDA device") != std::string::npos) {
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
    EXPECT_NE(r.err.find("runtime.device: cuda"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d / "runs"));
    GTEST_SKIP() << "no CUDA device: the training on cuda runs in scripts/device-check.sh";
  }
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_metrics(only_run(d), false);
}

TEST(CliTrain, KilledRunResumesToTheSameMetrics) {
  TempDir a, b;
  prepare(a);
  prepare(b);
  const std::vector<std::string> extra{"train.epochs=3", "train.milestones=[2]"};
  const auto full = run_motionlab(tiny_args(a, "selfmotion_ng", extra));
  ASSERT_EQ(full.exit_code, 0) << full.err;
  // Killed in epoch 3 (after the epoch-2 checkpoint), then started again.
  setenv("MOTIONLAB_TEST_KILL_AT", "motion:3:1", 1);
  const auto killed = run_motionlab(tiny_args(b, "selfmotion_ng", extra));
  unsetenv("MOTIONLAB_TEST_KILL_AT");
  EXPECT_NE(killed.exit_code, 0);
  EXPECT_FALSE(fs::exists(only_run(b) / "metrics.json"));
  const auto resumed = run_motionlab(tiny_args(b, "selfmotion_ng", extra));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("resuming motion from epoch 3"), std::string::npos) << resumed.err;
  auto ma = nlohmann::json::parse(read_file(only_run(a) / "metrics.json"));
  auto mb = nlohmann::json::parse(read_file(only_run(b) / "metrics.json"));
  for (const char* g : {"static", "slow", "fast"}) EXPECT_EQ(ma[g], mb[g]) << g;
  EXPECT_EQ(ma["val"]["static"], mb["val"]["static"]);
}

// One process per run folder: while another process holds the run's lock, `train` of the same experiment
// stops with one line naming the folder and the holder, and writes nothing into it.
TEST(CliTrain, ARunBeingTrainedIsNotTrainedASecondTime) {
  TempDir d;
  prepare(d);
  const auto args = tiny_args(d, "selfmotion_ng", {"train.epochs=1"});
  std::vector<std::string> show{"config", "show"};
  show.insert(show.end(), args.begin() + 1, args.end());
  const auto sh = run_motionlab(show);
  ASSERT_EQ(sh.exit_code, 0) << sh.err;
  const auto at = sh.out.find("run_id: ");
  ASSERT_NE(at, std::string::npos) << sh.out;
  const fs::path run = d / "runs" / sh.out.substr(at + 8, 64);
  fs::create_directories(run);
  {
    auto lock = FolderLock::try_acquire(run);
    ASSERT_TRUE(lock.has_value());
    EXPECT_FALSE(FolderLock::try_acquire(run).has_value());  // a second holder, even in one process, is refused
    const auto r = run_motionlab(args);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.err.find(run.string() + ": being trained by another motionlab process (pid " + std::to_string(::getpid()) + ")"),
              std::string::npos) << r.err;
    EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
    EXPECT_FALSE(fs::exists(run / "config.yaml"));
    EXPECT_FALSE(fs::exists(run / "status.json"));
  }
  const auto r = run_motionlab(args);  // the lock is released: it trains
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(run / "metrics.json"));
  EXPECT_TRUE(FolderLock::try_acquire(run).has_value());  // and its lock died with it
}

TEST(CliTrain, BadInputIsRefusedBeforeTraining) {
  TempDir d;
  auto r = run_motionlab(tiny_args(d, "selfmotion_ng", {"method=selfmotion"}));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("method"), std::string::npos) << r.err;
  r = run_motionlab(tiny_args(d, "selfmotion_ng"));  // no cache yet
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("run: motionlab data prepare"), std::string::npos) << r.err;
  EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
  r = run_motionlab(tiny_args(d, "selfmotion_ng", {"model.name=weakmotionnet"}));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("trains selfmotionnet"), std::string::npos) << r.err;
  // A penalty the catalogue does not know: the config file, the override and the key are named with the
  // closest name, before any training; nothing is written.
  r = run_motionlab(tiny_args(d, "selfmotion_ng", {"loss.penalty.name=cauchyy"}));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find(experiment("selfmotion_ng") + ": override 'loss.penalty.name=cauchyy': loss.penalty.name: expected one of"),
            std::string::npos) << r.err;
  EXPECT_NE(r.err.find("got 'cauchyy' (did you mean 'cauchy'?)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "runs"));
  // A cache with only the training split: the missing val split is named before training starts.
  auto p = run_motionlab({"data", "prepare", "--profile", "tiny", "--dataset", synth_fixture().string(), "--split", "train",
                          "runtime.cache_dir=" + (d / "cache").string()});
  ASSERT_EQ(p.exit_code, 0) << p.err;
  r = run_motionlab(tiny_args(d, "selfmotion_ng"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no samples for split 'val'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "runs"));
  // The cache of another data config (its folder given explicitly).
  r = run_motionlab(tiny_args(d, "selfmotion_ng", {"data.voxel_size=[0.5,0.5,0.4]"}));
  EXPECT_EQ(r.exit_code, 2);
  const auto cache = (*fs::directory_iterator(d / "cache")).path();
  r = run_motionlab(tiny_args(d, "selfmotion_ng", {"data.voxel_size=[0.5,0.5,0.4]", "--cache", cache.string()}));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("another data config"), std::string::npos) << r.err;
}

TEST(CliTrain, RunOfOtherDataIsKeptAsideAndRetrained) {
  TempDir d;
  fs::copy(synth_fixture(), d / "ds", fs::copy_options::recursive);
  auto args = [&] {
    return std::vector<std::string>{"train", experiment("selfmotion_ng"), "data.dataset=" + (d / "ds").string(),
                                    "runtime.cache_dir=" + (d / "cache").string(), "runtime.runs_dir=" + (d / "runs").string(),
                                    "runtime.threads=2", "train.epochs=1"};
  };
  auto prep = [&] {
    const auto p = run_motionlab({"data", "prepare", "--profile", "tiny", "--dataset", (d / "ds").string(),
                                  "runtime.cache_dir=" + (d / "cache").string()});
    ASSERT_EQ(p.exit_code, 0) << p.err;
  };
  prep();
  ASSERT_EQ(run_motionlab(args()).exit_code, 0);
  auto again = run_motionlab(args());
  EXPECT_NE(again.err.find("already done"), std::string::npos) << again.err;
  // The dataset changes under the same path and config: the old run is kept aside, a new one trained.
  d.write("ds/synth.json", read_file(d / "ds/synth.json") + " ");
  prep();
  again = run_motionlab(args());
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("trained on other data"), std::string::npos) << again.err;
  int stale = 0, runs = 0;
  for (const auto& e : fs::directory_iterator(d / "runs")) {
    ++runs;
    stale += e.path().string().find(".stale-") != std::string::npos;
  }
  EXPECT_EQ(runs, 2);
  EXPECT_EQ(stale, 1);
}

// Crash consistency. Every file motionlab writes is written whole and renamed into place, so a kill leaves
// the old file or the new one; a file cut short anyway (a damaged disk, a copy interrupted) is detected on
// the next read and handled: a cut last checkpoint is set aside and the previous one resumes the stage, a
// cut metrics.json is evaluated again, a cut cache entry is rebuilt by `data prepare`. Each ends with the
// metrics of an uninterrupted run.
namespace {

void cut_in_half(const fs::path& f) {
  const std::string bytes = read_file(f);
  write_file_atomic(f, bytes.substr(0, bytes.size() / 2));
}

nlohmann::json protocol_metrics(const fs::path& run) {
  auto m = nlohmann::json::parse(read_file(run / "metrics.json"));
  return {{"static", m["static"]}, {"slow", m["slow"]}, {"fast", m["fast"]}, {"val", m["val"]["static"]}};
}

}  // namespace

TEST(CliTrain, ACutCheckpointOrMetricsFileIsDetectedAndTheRunEndsAsIfWhole) {
  TempDir a, b;
  prepare(a);
  prepare(b);
  const std::vector<std::string> extra{"train.epochs=3", "train.milestones=[2]"};
  ASSERT_EQ(run_motionlab(tiny_args(a, "selfmotion_ng", extra)).exit_code, 0);
  const auto want = protocol_metrics(only_run(a));

  // Killed in epoch 3: the epoch-2 checkpoint is the last one, epoch 1's the previous one. Cut the last.
  setenv("MOTIONLAB_TEST_KILL_AT", "motion:3:1", 1);
  EXPECT_NE(run_motionlab(tiny_args(b, "selfmotion_ng", extra)).exit_code, 0);
  unsetenv("MOTIONLAB_TEST_KILL_AT");
  const fs::path run = only_run(b);
  ASSERT_TRUE(fs::exists(run / "checkpoints/motion_prev.pt"));
  cut_in_half(run / "checkpoints/motion_last.pt");
  auto r = run_motionlab(tiny_args(b, "selfmotion_ng", extra));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("motion_last.pt: unreadable"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("resuming motion from epoch 2 (the previous checkpoint)"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(run / "checkpoints/motion_last.pt.corrupt"));  // kept for a look
  EXPECT_EQ(protocol_metrics(run), want);
  // The epochs are logged once each (the redone epoch's old line is dropped).
  const std::string log = read_file(run / "train.jsonl");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 3) << log;

  // Both checkpoints cut: the stage starts again from its first epoch and still ends the same.
  cut_in_half(run / "checkpoints/motion_last.pt");
  cut_in_half(run / "checkpoints/motion_prev.pt");
  cut_in_half(run / "metrics.json");
  r = run_motionlab(tiny_args(b, "selfmotion_ng", extra));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("metrics.json is unreadable"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("motion_prev.pt: unreadable"), std::string::npos) << r.err;
  EXPECT_EQ(protocol_metrics(run), want);

  // A cut status.json: nothing says what the folder holds; it is kept aside and the run trains afresh.
  cut_in_half(run / "status.json");
  r = run_motionlab(tiny_args(b, "selfmotion_ng", extra));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("status.json is unreadable"), std::string::npos) << r.err;
  EXPECT_EQ(protocol_metrics(run), want);
  int aside = 0;
  for (const auto& e : fs::directory_iterator(b / "runs")) aside += e.path().string().find(".stale-") != std::string::npos;
  EXPECT_EQ(aside, 1);
}

TEST(CliTrain, ACutCacheEntryIsNamedAndRebuiltByPrepare) {
  TempDir d;
  prepare(d);
  fs::path cache;
  for (const auto& e : fs::directory_iterator(d / "cache")) cache = e.path();
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(cache / "samples")) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  ASSERT_FALSE(entries.empty());
  const fs::path victim = entries.front();  // every entry is read: by the training or by the evaluation
  cut_in_half(victim);
  auto r = run_motionlab(tiny_args(d, "selfmotion_ng", {"train.epochs=1"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  ASSERT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find(victim.filename().string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("motionlab data prepare"), std::string::npos) << r.err;
  const auto p = run_motionlab({"data", "prepare", "--profile", "tiny", "--dataset", synth_fixture().string(),
                                "runtime.cache_dir=" + (d / "cache").string()});
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.out.find(": 1 built, "), std::string::npos) << p.out;
  EXPECT_NE(p.err.find(victim.filename().string() + ": rebuilding"), std::string::npos) << p.err;
  r = run_motionlab(tiny_args(d, "selfmotion_ng", {"train.epochs=1"}));
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// A full disk, on a small tmpfs (root only: mount): the write that does not fit stops the command with one
// error line naming the file and the reason, the state before it stays readable (the previous checkpoint,
// status.json, the cache entries already built), and once there is room the same command goes on from there.
namespace {

class SmallDisk {
 public:
  SmallDisk(const fs::path& dir, std::uintmax_t bytes) : dir_(dir) {
    fs::create_directories(dir);
    mounted_ = std::system(("mount -t tmpfs -o size=" + std::to_string(bytes / 1024 + 1) + "k motionlab-test " + dir.string() +
                            " 2>/dev/null").c_str()) == 0;
  }
  ~SmallDisk() {
    if (mounted_) (void)std::system(("umount " + dir_.string()).c_str());
  }
  bool mounted() const { return mounted_; }
  bool grow(std::uintmax_t bytes) const {
    return std::system(("mount -o remount,size=" + std::to_string(bytes / 1024 + 1) + "k " + dir_.string()).c_str()) == 0;
  }

 private:
  fs::path dir_;
  bool mounted_ = false;
};

std::vector<std::string> error_lines(const ProcessResult& r) {
  std::vector<std::string> out;
  for (const auto& l : r.err_lines())
    if (l.rfind("error: ", 0) == 0) out.push_back(l);
  return out;
}

}  // namespace

TEST(CliTrain, AFullDiskStopsWithOneLineKeepsThePreviousStateAndResumesWhenThereIsRoom) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a small tmpfs";
  TempDir a, b;
  prepare(a);
  prepare(b);
  const std::vector<std::string> extra{"train.epochs=3", "train.milestones=[2]"};
  ASSERT_EQ(run_motionlab(tiny_args(a, "selfmotion_ng", extra)).exit_code, 0);
  const fs::path calm = only_run(a);
  const auto want = protocol_metrics(calm);
  const std::uintmax_t ckpt = fs::file_size(calm / "checkpoints/motion_last.pt");
  std::uintmax_t rest = 0;
  for (const auto& e : fs::recursive_directory_iterator(calm))
    if (e.is_regular_file() && e.path().extension() != ".pt") rest += (e.file_size() / 4096 + 1) * 4096;

  // Room for the other files and one and a half checkpoints: epoch 1's fits, epoch 2's does not (the
  // previous one is kept while the new one is written).
  SmallDisk disk(b / "disk", rest + ckpt * 3 / 2);
  if (!disk.mounted()) GTEST_SKIP() << "mount -t tmpfs is not allowed here";
  auto args = tiny_args(b, "selfmotion_ng", extra);
  args.push_back("runtime.runs_dir=" + (b / "disk/runs").string());
  auto r = run_motionlab(args);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const auto errors = error_lines(r);
  ASSERT_EQ(errors.size(), 1u) << r.err;
  EXPECT_NE(errors[0].find("motion_last.pt: write failed: No space left on device"), std::string::npos) << errors[0];
  const fs::path run = [&] {
    for (const auto& e : fs::directory_iterator(b / "disk/runs")) return e.path();
    return fs::path();
  }();
  EXPECT_EQ(nlohmann::json::parse(read_file(run / "status.json"))["state"], "running");
  EXPECT_TRUE(fs::exists(run / "checkpoints/motion_prev.pt"));
  EXPECT_FALSE(fs::exists(run / "metrics.json"));
  for (const auto& e : fs::directory_iterator(run / "checkpoints"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();  // no partial file left

  ASSERT_TRUE(disk.grow(64u << 20));
  r = run_motionlab(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("resuming motion from epoch 2 (the previous checkpoint)"), std::string::npos) << r.err;
  EXPECT_EQ(protocol_metrics(run), want);
}

TEST(CliTrain, AFullDiskDuringPrepareKeepsTheEntriesBuiltAndTheNextPrepareGoesOn) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a small tmpfs";
  TempDir a, b;
  prepare(a);
  std::uintmax_t total = 0;
  for (const auto& e : fs::recursive_directory_iterator(a / "cache"))
    if (e.is_regular_file()) total += (e.file_size() / 4096 + 1) * 4096;
  SmallDisk disk(b / "disk", total / 2);
  if (!disk.mounted()) GTEST_SKIP() << "mount -t tmpfs is not allowed here";
  const std::vector<std::string> args{"data", "prepare", "--profile", "tiny", "--dataset", synth_fixture().string(),
                                      "runtime.cache_dir=" + (b / "disk/cache").string()};
  auto r = run_motionlab(args);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const auto errors = error_lines(r);
  ASSERT_EQ(errors.size(), 1u) << r.err;
  EXPECT_NE(errors[0].find("No space left on device"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find(".mlc"), std::string::npos) << errors[0];
  ASSERT_TRUE(disk.grow(total * 2));
  r = run_motionlab(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto kept = r.out.find(" built, ");
  ASSERT_NE(kept, std::string::npos) << r.out;
  EXPECT_EQ(r.out.find(" built, 0 kept"), std::string::npos) << r.out;  // what was built before the disk filled is kept
  // The cache is whole: a training on it runs.
  auto t = tiny_args(b, "selfmotion_ng", {"train.epochs=1"});
  t[3] = "runtime.cache_dir=" + (b / "disk/cache").string();
  EXPECT_EQ(run_motionlab(t).exit_code, 0);
}

// `sweep run` passes each job's run id (`--expect-run-id`): a config that no longer resolves to it (a file it
// reads was edited after the sweep planned its jobs) is refused in one line naming both ids, with exit 2 and
// no run folder; the right id (or a prefix) trains as before.
TEST(CliTrain, AConfigThatNoLongerResolvesToTheSweepsRunIsRefused) {
  TempDir d;
  prepare(d);
  const auto show = run_motionlab({"config", "show", experiment("selfmotion_ng"), "data.dataset=" + synth_fixture().string()});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  const auto at = show.out.find("run_id: ");
  ASSERT_NE(at, std::string::npos) << show.out;
  const std::string id = show.out.substr(at + 8, 64);
  const auto bad = run_motionlab(tiny_args(d, "selfmotion_ng", {"--expect-run-id", "0123456789ab"}));
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("resolves to run " + id.substr(0, 12) + ", not the expected 0123456789ab (--expect-run-id)"), std::string::npos)
      << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_FALSE(fs::exists(d / "runs"));
  const auto ok = run_motionlab(tiny_args(d, "selfmotion_ng", {"--expect-run-id", id.substr(0, 12)}));
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(only_run(d).filename().string(), id);
}

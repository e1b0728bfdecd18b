// The Waymo path end to end as a user runs it: a synthetic world in Waymo's v1 format, `data prepare` of it
// with the waymo_tiny profile, training and evaluating WeakMotion-FB and WeakMotion-NG on it, and the
// Waymo protocol's bounds carried into an export and `eval metrics`.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fs.hpp"
#include "data/cache.hpp"
#include "data/sample_record.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;
namespace fs = std::filesystem;

namespace {

std::string experiment(const std::string& method) {
  return (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/waymo_tiny" / (method + ".yaml")).string();
}

std::vector<std::string> overrides(const TempDir& d) {
  return {"data.dataset=" + (d / "waymo").string(), "runtime.cache_dir=" + (d / "cache").string(),
          "runtime.runs_dir=" + (d / "runs").string(), "runtime.threads=2"};
}

}  // namespace

TEST(CliWaymo, SynthPrepareTrainAndEvaluateOnAWaymoWorld) {
  TempDir d;
  auto r = run_motionlab({"data", "synth", "--format", "waymo", "--profile", "tiny", "--out", (d / "waymo").string(), "--seed", "5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // 51 frames a segment: samples at frames 10, 20, 30, 40; one segment per split.
  std::vector<std::string> prep{"data", "prepare", "--config", experiment("weakmotion_fb")};
  for (const auto& o : overrides(d)) prep.push_back(o);
  r = run_motionlab(prep);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("12 samples (test 4, train 4, val 4): 12 built, 0 kept"), std::string::npos) << r.out;

  // A sample: 5 input frames, 10 GT steps, the three weak frames all labelled FG or BG by their boxes, and a
  // ground plane found in each (the vehicle frame's road at z = 0: the waymo profile's candidate height).
  fs::path cache;
  for (const auto& e : fs::directory_iterator(d / "cache")) cache = e.path();
  const auto manifest = nlohmann::json::parse(read_file(cache / "manifest.json"));
  EXPECT_EQ(manifest["data_config"]["format"], "waymo");
  const auto f = data::CacheFile::open(cache / "samples/0_1.mlc", manifest["config_hash"].get<std::string>(), true);
  const data::SampleRecord rec = data::read_sample(f);
  EXPECT_EQ(rec.voxel_counts.size(), 5u);
  EXPECT_EQ(rec.gt.steps, 10);
  EXPECT_EQ(f.meta()["frame"], 20);
  for (const auto& fr : rec.frames) {
    ASSERT_TRUE(fr.present && fr.labelled);
    EXPECT_TRUE(fr.ground_found);
    EXPECT_EQ(fr.n_raw, std::min<std::int64_t>(fr.n_raw, 50000));
    std::size_t fg = 0, ground = 0;
    for (std::size_t k = 0; k < fr.size(); ++k) fg += fr.fgbg[k] == 2, ground += fr.ground[k];
    EXPECT_GT(fg, 0u);
    EXPECT_GT(double(ground) / double(fr.size()), 0.2);
    EXPECT_LT(double(ground) / double(fr.size()), 0.99);
  }
  // Moving cells in the GT (|D| > 0.2 m at +1 s), over the train samples.
  std::size_t moving = 0, valid = 0;
  for (int k = 0; k < 4; ++k) {
    const auto s = data::read_sample(data::CacheFile::open(cache / ("samples/0_" + std::to_string(k) + ".mlc"), "", true));
    const std::size_t P = s.gt.cell_count();
    for (std::size_t p = 0; p < P; ++p) {
      const float* last = &s.gt.disp[(std::size_t(9) * P + p) * 2];
      valid += s.gt.valid[9 * P + p];
      moving += std::hypot(last[0], last[1]) > 0.2 && s.gt.valid[9 * P + p];
    }
  }
  EXPECT_GT(valid, 1000u);
  EXPECT_GT(moving, 10u) << "the tiny world's agents move";

  for (const char* method : {"weakmotion_fb", "weakmotion_ng"}) {
    std::vector<std::string> train{"train", experiment(method)};
    for (const auto& o : overrides(d)) train.push_back(o);
    r = run_motionlab(train);
    ASSERT_EQ(r.exit_code, 0) << method << ": " << r.err;
    EXPECT_NE(r.out.find("test:"), std::string::npos) << r.out;
  }
  for (const auto& run : fs::directory_iterator(d / "runs")) {
    if (!fs::exists(run.path() / "metrics.json")) continue;  // the PreSegNet stage's folder
    const auto m = nlohmann::json::parse(read_file(run.path() / "metrics.json"));
    EXPECT_GT(m["static"]["count"].get<int>(), 100);
    EXPECT_GT(m["slow"]["count"].get<int>() + m["fast"]["count"].get<int>(), 0);
    for (const char* g : {"static", "slow", "fast"}) EXPECT_TRUE(std::isfinite(m[g]["mean"].get<double>())) << g;
    // The export carries the run's protocol (static 0.02 m, fast [5, 40)): `eval metrics` gives its numbers.
    const fs::path exp = d / ("exp-" + run.path().filename().string());
    r = run_motionlab({"eval", run.path().string(), "--export", exp.string(), "--threads", "2"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto samples = nlohmann::json::parse(read_file(exp / "eval_samples.json"));
    EXPECT_EQ(samples["protocol"]["static_threshold"], 0.02);
    EXPECT_EQ(samples["protocol"]["fast_to"], 40.0);
    r = run_motionlab({"eval", "metrics", "--inputs", exp.string(), "--out", (exp / "again.json").string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto again = nlohmann::json::parse(read_file(exp / "again.json"));
    for (const char* g : {"static", "slow", "fast"}) EXPECT_EQ(again[g], m[g]) << g;
  }
}

// `motionlab eval metrics` reproduces the reference evaluation on the golden inputs; bad inputs are named.
#include <gtest/gtest.h>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "core/fs.hpp"
#include "core/npy.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;

TEST(CliEval, MetricsReproduceTheReferenceEvaluation) {
  TempDir d;
  const auto golden = data_path("golden/reference-seed0");
  const auto r = run_motionlab({"eval", "metrics", "--inputs", golden.string(), "--out", (d / "m.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto got = nlohmann::json::parse(read_file(d / "m.json"));
  const auto want = nlohmann::json::parse(read_file(golden / "expected.json"))["evaluation"];
  for (const char* g : {"static", "slow", "fast"}) {
    EXPECT_EQ(got[g]["count"], want[g]["count"]) << g;
    for (const char* k : {"mean", "median"}) {
      const double w = want[g][k], x = got[g][k];
      EXPECT_NEAR(x, w, 1e-5 * std::max(1.0, std::abs(w))) << g << "." << k;
    }
  }
  for (const char* k : {"bg_acc", "fg_acc", "overall_acc"}) EXPECT_NEAR(double(got[k]), double(want[k]), 1e-9) << k;
}

TEST(CliEval, MetricsNameMissingOrMisshapenInputs) {
  TempDir d;
  const auto golden = data_path("golden/reference-seed0");
  for (const char* f : {"eval_gt_disp.npy", "eval_valid.npy", "eval_non_empty.npy"}) {
    d.write(std::string("in/") + f, read_file(golden / f));
  }
  auto r = run_motionlab({"eval", "metrics", "--inputs", (d / "in").string(), "--out", (d / "m.json").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("eval_pred_disp_0p5s.npy: missing input"), std::string::npos) << r.err;
  d.write("in/eval_pred_disp_0p5s.npy", read_file(golden / "eval_fgbg_logits.npy"));
  d.write("in/eval_valid.npy", read_file(golden / "eval_non_empty.npy"));
  r = run_motionlab({"eval", "metrics", "--inputs", (d / "in").string(), "--out", (d / "m.json").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("eval_valid.npy: shape (64, 64), expected (20, 64, 64)"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d / "m.json"));
}

TEST(CliEval, FgbgFromScoresOneExportsMotionUnderAnothersHead) {
  TempDir d;
  const auto golden = data_path("golden/reference-seed0");
  // Another "head": the golden logits with the two channels swapped (FG where the golden head says BG).
  NpyArray logits = read_npy(golden / "eval_fgbg_logits.npy");
  ASSERT_EQ(logits.shape.size(), 3u);
  const std::size_t half = logits.data.size() / 2;
  std::swap_ranges(logits.data.begin(), logits.data.begin() + std::ptrdiff_t(half), logits.data.begin() + std::ptrdiff_t(half));
  std::filesystem::create_directories(d / "head");
  write_npy(d / "head/eval_fgbg_logits.npy", logits);
  // The same inputs with that head copied in: what --fgbg-from must score.
  for (const char* f : {"eval_gt_disp.npy", "eval_valid.npy", "eval_pred_disp_0p5s.npy", "eval_cat_map.npy", "eval_non_empty.npy"}) {
    d.write(std::string("merged/") + f, read_file(golden / f));
  }
  write_npy(d / "merged/eval_fgbg_logits.npy", logits);

  auto r = run_motionlab({"eval", "metrics", "--inputs", golden.string(), "--fgbg-from", (d / "head").string(), "--out", (d / "a.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_motionlab({"eval", "metrics", "--inputs", (d / "merged").string(), "--out", (d / "b.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_motionlab({"eval", "metrics", "--inputs", golden.string(), "--out", (d / "own.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto a = nlohmann::json::parse(read_file(d / "a.json"));
  const auto b = nlohmann::json::parse(read_file(d / "b.json")), own = nlohmann::json::parse(read_file(d / "own.json"));
  EXPECT_EQ(a["fgbg_from"], (d / "head").string());
  a.erase("fgbg_from");
  EXPECT_EQ(a, b);
  // The head acts: swapped channels turn the accuracies around and zero other cells.
  EXPECT_NEAR(double(a["bg_acc"]), 1.0 - double(own["bg_acc"]), 1e-9);
  EXPECT_NE(a["static"]["mean"], own["static"]["mean"]);

  // A folder without logits, logits of another grid, and the logits of other samples are refused.
  std::filesystem::create_directories(d / "nohead");
  r = run_motionlab({"eval", "metrics", "--inputs", golden.string(), "--fgbg-from", (d / "nohead").string(), "--out", (d / "c.json").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nohead/eval_fgbg_logits.npy: missing input"), std::string::npos) << r.err;
  std::filesystem::create_directories(d / "small");
  write_npy(d / "small/eval_fgbg_logits.npy", NpyArray::zeros(DType::kFloat32, {2, 8, 8}));
  r = run_motionlab({"eval", "metrics", "--inputs", golden.string(), "--fgbg-from", (d / "small").string(), "--out", (d / "c.json").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("small/eval_fgbg_logits.npy: shape (2, 8, 8), expected"), std::string::npos) << r.err;
  d.write("merged/eval_samples.json", R"({"samples": ["scene-0001/0", "scene-0001/1"]})");
  d.write("head/eval_samples.json", R"({"samples": ["scene-0001/0", "scene-0002/1"]})");
  r = run_motionlab({"eval", "metrics", "--inputs", (d / "merged").string(), "--fgbg-from", (d / "head").string(), "--out", (d / "c.json").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("head/eval_samples.json: field 'samples' differs from"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(d / "c.json"));
}

// `motionlab eval metrics` reproduces the reference evaluation on the golden inputs; bad inputs are named.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/fs.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;

TEST(CliEval, MetricsReproduceTheReferenceEvaluation) {
  TempDir d;
  const auto golden = shared_dir() / "golden/reference-seed0";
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
  const auto golden = shared_dir() / "golden/reference-seed0";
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

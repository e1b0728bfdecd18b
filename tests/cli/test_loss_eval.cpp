// `motionlab loss eval` on the golden inputs, as a user runs it; bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/fs.hpp"
#include "core/npy.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;

namespace {
std::string golden_dir() { return (data_path("golden/reference-seed0")).string(); }
nlohmann::json expected() {
  return nlohmann::json::parse(read_file(data_path("golden/reference-seed0/expected.json")));
}
}  // namespace

TEST(CliLossEval, CcdCvprReproducesTheGoldenValuesAndWritesTheGradient) {
  TempDir d;
  for (const auto& [name, epoch] : {std::pair<std::string, int>{"ccd_no_reweight", 1}, {"ccd_reweight", 20}}) {
    const auto out = d / (name + "/result.json");
    const auto r = run_motionlab({"loss", "eval", "--loss", "ccd_cvpr", "--inputs", golden_dir(), "--out", out.string(),
                                  "epoch=" + std::to_string(epoch)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(read_file(out));
    const auto want = expected()[name + "_exact_nn"];
    EXPECT_NEAR(j["loss"].get<double>(), want["loss"].get<double>(), 1e-5 * want["loss"].get<double>());
    EXPECT_NEAR(j["grad_abs_sum"].get<double>(), want["grad_abs_sum"].get<double>(), 1e-5);
    EXPECT_EQ(j["skipped_samples"].get<int>(), 0);
    EXPECT_TRUE(j["terms"].contains("chamfer_future"));
    const NpyArray grad = read_npy(d / (name + "/grad.npy"));
    EXPECT_EQ(grad.shape, (std::vector<std::int64_t>{2, 256, 256}));
  }
}

TEST(CliLossEval, SegLossAndOptions) {
  TempDir d;
  const auto r = run_motionlab(
      {"loss", "eval", "--loss", "fgbg_seg", "--inputs", golden_dir(), "--out", (d / "seg.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(read_file(d / "seg.json"));
  const double want = expected()["fgbg_seg_loss"]["loss"].get<double>();
  EXPECT_NEAR(j["loss"].get<double>(), want, 1e-5 * want);
  // Options change the value: the paper's RCCD with a barron penalty.
  const auto b = run_motionlab({"loss", "eval", "--loss", "rccd_smooth", "--inputs", golden_dir(), "--out",
                                (d / "b.json").string(), "penalty.name=barron", "penalty.alpha=0", "epoch=20"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto jb = nlohmann::json::parse(read_file(d / "b.json"));
  EXPECT_GT(jb["loss"].get<double>(), 0.0);
  EXPECT_EQ(jb["options"]["penalty"]["name"], "barron");
}

// The penalty added as docs/extending.md's worked example (truncated_l1, a bounded penalty with its own
// parameter: three lines in two files and its function) is everywhere a penalty is: `motionlab list`,
// `config keys`, `loss eval` with its parameter, and a sweep axis over it and its parameter.
TEST(CliLossEval, ANewPenaltyAndItsParameterAreEverywhereAPenaltyIs) {
  TempDir d;
  EXPECT_NE(run_motionlab({"list", "penalty"}).out.find("truncated_l1"), std::string::npos);
  EXPECT_NE(run_motionlab({"config", "keys"}).out.find("loss.penalty.truncation"), std::string::npos);
  double loss[2];
  for (int i = 0; i < 2; ++i) {
    const auto out = d / ("t" + std::to_string(i) + ".json");
    const auto r = run_motionlab({"loss", "eval", "--loss", "rccd_smooth", "--inputs", golden_dir(), "--out", out.string(),
                                  "penalty.name=truncated_l1", "penalty.truncation=" + std::string(i ? "0.05" : "3")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(read_file(out));
    EXPECT_EQ(j["options"]["penalty"]["name"], "truncated_l1");
    loss[i] = j["loss"].get<double>();
  }
  EXPECT_LT(loss[1], loss[0]);  // a lower cap, a smaller loss
  d.write("s.yaml", "name: trunc\nbase: " + (source_dir() / "experiments/tiny/selfmotion_ng.yaml").string() +
                        "\nseeds: [0]\naxes:\n  - grid: {loss.penalty.name: [truncated_l1], loss.penalty.truncation: [2.0, 3.0]}\n");
  const auto plan = run_motionlab({"sweep", "plan", (d / "s.yaml").string(), "--db", (d / "db.sqlite").string()});
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  EXPECT_NE(plan.out.find("trunc: 2 jobs"), std::string::npos) << plan.out;
  EXPECT_NE(plan.out.find("loss.penalty.truncation=2"), std::string::npos) << plan.out;
}

TEST(CliLossEval, BadInputIsOneLineExitTwoNothingWritten) {
  TempDir d;
  d.write("partial/pc_current.npy", "not npy");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--loss", "rccd_smoth", "--inputs", golden_dir()}, "unknown loss 'rccd_smoth' (did you mean 'rccd_smooth'?)"},
      {{"--loss", "rccd", "--inputs", golden_dir(), "epoch=0"}, "epoch: expected an integer in [1, 100000]"},
      {{"--loss", "rccd", "--inputs", golden_dir(), "penalty.nme=l1"}, "did you mean 'penalty.name'?"},
      {{"--loss", "rccd", "--inputs", golden_dir(), "penalty.name=l3"}, "penalty.name: expected one of barron, cauchy"},
      {{"--loss", "rccd", "--inputs", (d / "nowhere").string()}, "--inputs must be a folder"},
      {{"--loss", "rccd", "--inputs", (d / "partial").string()}, "pc_current.npy: not a supported .npy file"},
  };
  for (const auto& [args, message] : cases) {
    std::vector<std::string> argv = {"loss", "eval", "--out", (d / "out/r.json").string()};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto r = run_motionlab(argv);
    EXPECT_EQ(r.exit_code, 2) << message << ": " << r.err;
    ASSERT_EQ(r.err_lines().size(), 1u) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(d / "out")) << message;
  }
}

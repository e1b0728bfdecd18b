// `motionlab model summary|import|run` as a user runs them.
#include <gtest/gtest.h>

#include "core/npy.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;

namespace {
std::string golden_ref(const std::string& f) { return (data_path("golden/reference-ckpt-seed1") / f).string(); }
}  // namespace

TEST(CliModel, SummaryPrintsTheParameterLine) {
  const auto w = run_motionlab({"model", "summary", "--model", "weakmotionnet"});
  ASSERT_EQ(w.exit_code, 0) << w.err;
  EXPECT_NE(w.out.find("\nparameters: 7936164\n"), std::string::npos);
  EXPECT_NE(w.out.find("stpn.conv3d_1.conv3d"), std::string::npos);
  EXPECT_NE(w.out.find("output disp: [1, 2, 256, 256]"), std::string::npos) << w.out;
  const auto p = run_motionlab({"model", "summary", "--model", "presegnet"});
  EXPECT_NE(p.out.find("\nparameters: 7864770\n"), std::string::npos);
  const auto t = run_motionlab({"model", "summary", "--model", "selfmotionnet", "--profile", "tiny"});
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("output disp: [1, 2, 64, 64]"), std::string::npos) << t.out;
  const auto bad = run_motionlab({"model", "summary", "--model", "motionnett"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err_lines().size(), 1u);
}

TEST(CliModel, ImportAndRunReproduceTheReferenceOutputs) {
  TempDir d;
  const auto imp = run_motionlab({"model", "import", "--from", golden_ref("weakmotionnet.pth"), "--model", "weakmotionnet",
                                  "--out", (d / "wm.ckpt").string()});
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  const auto run = run_motionlab({"model", "run", "--model", "weakmotionnet", "--weights", (d / "wm.ckpt").string(),
                                  "--input", golden_ref("bev.npy"), "--out", (d / "out").string()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const std::string name : {"disp", "fgbg"}) {
    const NpyArray got = read_npy(d / ("out/" + name + ".npy")), want = read_npy(golden_ref(name + ".npy"));
    ASSERT_EQ(got.shape, want.shape);
    double max_diff = 0;
    for (std::int64_t i = 0; i < got.numel(); ++i)
      max_diff = std::max(max_diff, double(std::abs(got.as<float>()[i] - want.as<float>()[i])));
    EXPECT_LT(max_diff, 1e-4) << name;
  }
}

TEST(CliModel, BadInputIsOneLineExitTwo) {
  TempDir d;
  d.write("junk.pth", "not a zip at all, just text that is long enough");
  NpyArray bev = NpyArray::zeros(DType::kFloat32, {4, 32, 32, 13});
  write_npy(d / "bev4.npy", bev);
  write_npy(d / "bev_i32.npy", NpyArray::zeros(DType::kInt32, {5, 32, 32, 13}));
  const auto imp = run_motionlab({"model", "import", "--from", golden_ref("weakmotionnet.pth"), "--model", "weakmotionnet",
                                  "--out", (d / "wm.ckpt").string()});
  ASSERT_EQ(imp.exit_code, 0);
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"import", "--from", (d / "junk.pth").string(), "--model", "weakmotionnet", "--out", (d / "x.ckpt").string()},
       "not a readable PyTorch checkpoint"},
      {{"import", "--from", golden_ref("weakmotionnet.pth"), "--model", "presegnet", "--out", (d / "x.ckpt").string()},
       "unexpected keys for presegnet"},
      {{"import", "--from", golden_ref("weakmotionnet.pth"), "--model", "weakmotionnet", "--profile", "cpu", "--out",
        (d / "x.ckpt").string()},
       "has shape"},
      {{"run", "--model", "weakmotionnet", "--weights", (d / "wm.ckpt").string(), "--input", (d / "bev4.npy").string(),
        "--out", (d / "o").string()},
       "expected shape (5, H, W, 13)"},
      {{"run", "--model", "weakmotionnet", "--weights", (d / "wm.ckpt").string(), "--input",
        (d / "bev_i32.npy").string(), "--out", (d / "o").string()},
       "expected uint8 or float32"},
      {{"run", "--model", "presegnet", "--weights", (d / "wm.ckpt").string(), "--input", golden_ref("bev.npy"), "--out",
        (d / "o").string()},
       "holds a weakmotionnet, not a presegnet"},
      {{"run", "--model", "weakmotionnet", "--weights", golden_ref("weakmotionnet.pth"), "--input", golden_ref("bev.npy"), "--out",
        (d / "o").string()},
       "not a motionlab checkpoint"},
  };
  for (const auto& [args, message] : cases) {
    std::vector<std::string> argv = {"model"};
    argv.insert(argv.end(), args.begin(), args.end());
    const auto r = run_motionlab(argv);
    EXPECT_EQ(r.exit_code, 2) << message << ": " << r.err;
    ASSERT_EQ(r.err_lines().size(), 1u) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(d / "x.ckpt"));
  EXPECT_FALSE(std::filesystem::exists(d / "o"));
}

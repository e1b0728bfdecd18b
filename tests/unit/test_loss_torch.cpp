// The loss library: golden values of the public CCD and seg loss, finite-difference gradients, the Barron
// special cases, robustness and zero-loss properties, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <torch/torch.h>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/npy_torch.hpp"
#include "loss/motion_loss.hpp"
#include "loss/seg_loss.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::loss;

namespace {

std::filesystem::path golden_dir() { return test::data_path("golden/reference-seed0"); }
torch::Tensor golden(const std::string& name) { return read_npy_tensor(golden_dir() / (name + ".npy")); }
nlohmann::json expected() { return nlohmann::json::parse(read_file(golden_dir() / "expected.json")); }

MotionLossSample golden_sample() {
  MotionLossSample s;
  s.past = golden("pc_past");
  s.current = golden("pc_current");
  s.future = golden("pc_future");
  s.non_empty = golden("non_empty_map");
  return s;
}

struct Eval {
  double loss;
  torch::Tensor grad;
  LossResult result;
};

Eval run(const MotionLossOptions& o, const std::vector<MotionLossSample>& batch, torch::Tensor disp,
         const data::BevGrid& grid, int epoch) {
  disp = disp.detach().clone().requires_grad_(true);
  LossResult r = motion_loss(disp, batch, o, grid, epoch, 2);
  r.total.backward();
  return {r.total.item<double>(), disp.grad(), r};
}

MotionLossOptions preset(const std::string& name) { return loss_presets().get(name).options; }

// A small grid (16 x 16 cells of 1 m) and random clustered point sets with plausible motion.
data::BevGrid small_grid() {
  data::BevGrid g;
  g.x_range = {-8, 8};
  g.y_range = {-8, 8};
  g.voxel = {1.0, 1.0, 0.4};
  return g;
}

MotionLossSample random_sample(int n, std::uint64_t seed) {
  torch::manual_seed(seed);
  auto cloud = [&](double shift) {
    torch::Tensor p = torch::rand({n, 3}, torch::kFloat64) * 12 - 6;
    p.select(1, 2).mul_(0.3);
    p.select(1, 0).add_(shift);
    return (p + 0.1 * torch::randn({n, 3}, torch::kFloat64)).clamp(-7.9, 7.9).to(torch::kFloat32);
  };
  MotionLossSample s;
  s.current = cloud(0);
  s.future = cloud(0.4);
  s.past = cloud(-0.4);
  s.static_points = cloud(0) + torch::tensor({0.f, 0.f, -1.f});
  s.non_empty = torch::ones({16, 16});
  return s;
}

// Central differences of the loss in float64 at `count` random cells with a non-zero gradient.
void check_gradient(const MotionLossOptions& o, int epoch, const std::string& what) {
  const data::BevGrid g = small_grid();
  std::vector<MotionLossSample> batch = {random_sample(60, 11), random_sample(45, 12)};
  torch::manual_seed(5);
  const torch::Tensor disp = 0.3 * torch::randn({2, 2, 16, 16}, torch::kFloat64);
  const Eval e = run(o, batch, disp, g, epoch);
  ASSERT_TRUE(std::isfinite(e.loss)) << what;
  const torch::Tensor flat_grad = e.grad.reshape({-1});
  const torch::Tensor nz = torch::nonzero(flat_grad.abs() > 1e-9).reshape({-1});
  ASSERT_GT(nz.size(0), 10) << what;
  const double h = 1e-6;
  int checked = 0;
  for (std::int64_t k = 0; k < nz.size(0) && checked < 40; k += std::max<std::int64_t>(1, nz.size(0) / 40), ++checked) {
    const std::int64_t idx = nz[k].item<std::int64_t>();
    torch::Tensor dp = disp.clone(), dm = disp.clone();
    dp.view({-1})[idx] += h;
    dm.view({-1})[idx] -= h;
    torch::NoGradGuard ng;
    const double lp = motion_loss(dp, batch, o, g, epoch, 1).total.item<double>();
    const double lm = motion_loss(dm, batch, o, g, epoch, 1).total.item<double>();
    const double fd = (lp - lm) / (2 * h);
    const double an = flat_grad[idx].item<double>();
    EXPECT_NEAR(an, fd, 1e-6 + 1e-4 * std::abs(fd)) << what << " at flat index " << idx;
  }
}

}  // namespace

TEST(CcdGolden, MatchesReferenceExactNeighboursAtEpoch1And20) {
  const auto exp = expected();
  const data::BevGrid grid;  // 256 x 256, 0.25 m, [-32, 32]
  const torch::Tensor disp = golden("disp_pred").unsqueeze(0);
  for (const auto& [name, epoch] : {std::pair<std::string, int>{"ccd_no_reweight", 1}, {"ccd_reweight", 20}}) {
    const Eval e = run(preset("ccd_cvpr"), {golden_sample()}, disp, grid, epoch);
    const double exact = exp[name + "_exact_nn"]["loss"].get<double>();
    const double ref = exp[name]["loss"].get<double>();
    EXPECT_NEAR(e.loss, exact, 1e-5 * std::abs(exact)) << name;
    EXPECT_NEAR(e.loss, ref, 1e-4 * std::abs(ref)) << name;
    const torch::Tensor g_exact = golden(name + "_exact_nn_grad");
    const double max_diff = (e.grad.squeeze(0) - g_exact).abs().max().item<double>();
    EXPECT_LT(max_diff, 1e-6) << name;
    EXPECT_NEAR(e.grad.abs().sum().item<double>(), exp[name + "_exact_nn"]["grad_abs_sum"].get<double>(), 1e-5) << name;
    // The reference's own neighbours differ at a handful of cells only.
    const torch::Tensor g_ref = golden(name + "_grad");
    EXPECT_LT((e.grad.squeeze(0) - g_ref).abs().gt(1e-6).sum().item<std::int64_t>(), 50) << name;
  }
}

TEST(SegGolden, MatchesReferenceLossAndGradient) {
  const auto exp = expected()["fgbg_seg_loss"];
  torch::Tensor logits = golden("fgbg_logits").unsqueeze(0).requires_grad_(true);
  SegLossSample s{golden("pc_current"), golden("point_labels"), 1.0};
  const torch::Tensor l = fgbg_seg_loss(logits, {s}, 0.005, data::BevGrid());
  l.backward();
  const double want = exp["loss"].get<double>();
  EXPECT_NEAR(l.item<double>(), want, 1e-5 * want);
  const torch::Tensor g = golden("fgbg_seg_grad");
  const double scale = g.abs().max().item<double>();
  EXPECT_LT((logits.grad().squeeze(0) - g).abs().max().item<double>(), 1e-5 * scale);
  EXPECT_NEAR(logits.grad().abs().sum().item<double>(), exp["grad_abs_sum"].get<double>(),
              1e-5 * exp["grad_abs_sum"].get<double>());
}

TEST(SegLoss, WeightsAndEmptySamples) {
  const data::BevGrid g = small_grid();
  torch::manual_seed(0);
  torch::Tensor logits = torch::randn({3, 2, 16, 16});
  const torch::Tensor pts = torch::tensor({{0.5f, 0.5f, 0.f}, {-3.5f, 2.5f, 0.f}, {1.5f, -6.5f, 0.f}});
  const torch::Tensor labels = torch::tensor({2, 1, 3}, torch::kUInt8);
  SegLossSample a{pts, labels, 1.0}, none{pts, torch::full({3}, 3, torch::kUInt8), 1.0}, off{pts, labels, 0.0};
  const double la = fgbg_seg_loss(logits.narrow(0, 0, 1), {a}, 0.005, g).item<double>();
  // Hand computation: cell (8, 8) FG with weight 1, cell (4, 10) BG with weight 0.005, normalised by 2.
  auto ce = [&](int i, int j, int cls) {
    const torch::Tensor l = logits[0].index({torch::indexing::Slice(), i, j});
    return -torch::log_softmax(l, 0)[cls].item<double>();
  };
  EXPECT_NEAR(la, (ce(8, 8, 1) + 0.005 * ce(4, 10, 0)) / (2 + 1e-6), 1e-6);
  // Samples without labels or with omega = 0 count in the batch mean with 0.
  const double lb = fgbg_seg_loss(torch::cat({logits.narrow(0, 0, 1), logits.narrow(0, 0, 1), logits.narrow(0, 0, 1)}),
                                  {a, none, off}, 0.005, g)
                        .item<double>();
  EXPECT_NEAR(lb, la / 3, 1e-7);
  EXPECT_THROW(fgbg_seg_loss(logits.narrow(0, 0, 1), {SegLossSample{pts, torch::tensor({2, 1}, torch::kUInt8), 1.0}},
                             0.005, g),
               InputError);
}

TEST(Penalties, DefinitionsAndBarronSpecialCases) {
  torch::manual_seed(1);
  const torch::Tensor r = torch::randn({200, 3}, torch::kFloat64) * 2;
  const torch::Tensor s = r.pow(2).sum(1);
  auto pen = [&](const std::string& name, double scale = 1.0, double alpha = 0.0) {
    PenaltyOptions o;
    o.name = name;
    o.scale = scale;
    o.alpha = alpha;
    return apply_penalty(r, o);
  };
  auto same = [](const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<double>() < 1e-12; };
  EXPECT_TRUE(same(pen("l2"), s));
  EXPECT_TRUE(same(pen("l1"), r.abs().sum(1)));
  EXPECT_TRUE(same(pen("welsch_leclerc"), 1 - torch::exp(-s / 2)));
  EXPECT_TRUE(same(pen("geman_mcclure"), s / (s + 1)));
  EXPECT_TRUE(same(pen("cauchy"), torch::log(0.5 * s + 1)));
  EXPECT_TRUE(same(pen("cauchy", 2.0), torch::log(0.5 * s / 4 + 1)));
  // Truncated L1: L1 up to the cap (3 units of c by default), the cap beyond; its cap is an option.
  EXPECT_TRUE(same(pen("truncated_l1"), torch::clamp_max(r.abs().sum(1), 3.0)));
  EXPECT_GT((r.abs().sum(1) > 3.0).sum().item<int>(), 0);  // the residuals reach past the cap
  PenaltyOptions capped;
  capped.name = "truncated_l1", capped.scale = 0.5, capped.truncation = 1.5;
  EXPECT_TRUE(same(apply_penalty(r, capped), torch::clamp_max(r.abs().sum(1) / 0.5, 1.5)));
  // Barron's family, up to the constant factors of its parameterisation.
  EXPECT_TRUE(same(pen("barron", 1.0, 2.0), 0.5 * pen("l2")));                  // L2
  EXPECT_TRUE(same(pen("barron", 1.0, 1.0), torch::sqrt(s + 1) - 1));           // Charbonnier
  EXPECT_TRUE(same(pen("barron", 1.0, 0.0), torch::log(0.5 * s + 1)));          // Cauchy
  EXPECT_TRUE(same(pen("barron", 0.5, -2.0), 2.0 * pen("geman_mcclure")));      // Geman-McClure
  EXPECT_TRUE(same(pen("barron", 1.0, -1e7), pen("welsch_leclerc")));           // Welsch (alpha -> -inf)
  // Continuity of the general formula next to its special cases (the gap grows like |2 - alpha| s^2, so
  // measure it relative to 1 + s^2).
  auto rel_gap = [&](const torch::Tensor& a, const torch::Tensor& b) {
    return ((a - b).abs() / (1 + s * s)).max().item<double>();
  };
  EXPECT_LT(rel_gap(pen("barron", 1.0, 1.99999), 0.5 * pen("l2")), 1e-4);
  EXPECT_LT(rel_gap(pen("barron", 1.0, 1e-5), torch::log(0.5 * s + 1)), 1e-4);
  EXPECT_LT(rel_gap(pen("barron", 1.0, -2e4), pen("welsch_leclerc")), 1e-3);
  // Scale: residuals are measured in units of c.
  EXPECT_TRUE(same(pen("geman_mcclure", 2.0), (s / 4) / (s / 4 + 1)));
  EXPECT_THROW(pen("geman_mcclur"), InputError);
}

TEST(PenaltyGradients, FiniteDifferences) {
  // Every registered penalty (a new one is checked without touching this test), at its default options.
  ASSERT_GE(penalties().names().size(), 6u);
  for (const std::string& name : penalties().names()) {
    torch::manual_seed(2);
    const torch::Tensor r = (torch::randn({30, 3}, torch::kFloat64) * 1.5).requires_grad_(true);
    PenaltyOptions o;
    o.name = name;
    apply_penalty(r, o).sum().backward();
    const torch::Tensor rd = r.detach();
    for (std::int64_t i = 0; i < rd.numel(); ++i) {
      torch::Tensor p = rd.clone(), m = rd.clone();
      p.view({-1})[i] += 1e-6;
      m.view({-1})[i] -= 1e-6;
      const double fd = (apply_penalty(p, o).sum() - apply_penalty(m, o).sum()).item<double>() / 2e-6;
      EXPECT_NEAR(r.grad().view({-1})[i].item<double>(), fd, 1e-6) << name << " " << i;
    }
  }
  for (double alpha : {1.0, 0.0, -2.0, -7.5, 1.5}) {
    torch::manual_seed(3);
    const torch::Tensor r = (torch::randn({20, 3}, torch::kFloat64)).requires_grad_(true);
    PenaltyOptions o;
    o.name = "barron";
    o.alpha = alpha;
    o.scale = 0.7;
    apply_penalty(r, o).sum().backward();
    for (std::int64_t i = 0; i < r.numel(); ++i) {
      torch::Tensor p = r.detach().clone(), m = r.detach().clone();
      p.view({-1})[i] += 1e-6;
      m.view({-1})[i] -= 1e-6;
      const double fd = (apply_penalty(p, o).sum() - apply_penalty(m, o).sum()).item<double>() / 2e-6;
      EXPECT_NEAR(r.grad().view({-1})[i].item<double>(), fd, 1e-6) << "barron " << alpha;
    }
  }
}

TEST(MotionLossGradients, FiniteDifferencesForEveryPresetTermAndCombination) {
  ASSERT_GE(loss_presets().names().size(), 9u);
  for (const std::string& name : loss_presets().names()) check_gradient(preset(name), 20, name + " (weights on)");
  check_gradient(preset("rccd_smooth"), 1, "rccd_smooth (warm-up, weights off)");
  MotionLossOptions barron = preset("rccd_smooth");
  barron.penalty.name = "barron";
  barron.penalty.alpha = 0.5;
  check_gradient(barron, 20, "barron alpha 0.5");
  MotionLossOptions radius = preset("rccd_smooth");
  radius.smooth_radius = 1.5;
  radius.smooth_k = 4;
  check_gradient(radius, 20, "smoothness in a radius");
  MotionLossOptions smooth_only = preset("chamfer_l2");
  smooth_only.smooth_weight = 3.0;
  smooth_only.static_weight = 0.0;
  check_gradient(smooth_only, 1, "L2 + weighted smoothness");
}

TEST(MotionLoss, ZeroForAPerfectRigidMotionWithoutOutliers) {
  const data::BevGrid g = small_grid();
  torch::manual_seed(7);
  const torch::Tensor cur = (torch::rand({300, 3}) * 6 - 3);
  const torch::Tensor t = torch::tensor({0.75f, -0.5f, 0.f});
  MotionLossSample s;
  s.current = cur;
  s.future = cur + t;
  s.past = cur - t;
  torch::Tensor disp = torch::zeros({1, 2, 16, 16});
  disp[0][0].fill_(0.75);
  disp[0][1].fill_(-0.5);
  for (const auto& name : loss_presets().names()) {
    MotionLossOptions o = preset(name);
    s.non_empty = torch::zeros({16, 16});
    s.non_empty.narrow(0, 5, 6).narrow(1, 5, 6).fill_(1);  // the cells of the points: no BG cell in ccd_cvpr
    const Eval e = run(o, {s}, disp, g, 20);
    EXPECT_NEAR(e.loss, 0.0, 1e-7) << name;
    // The diagnostic motion_length: every point moves by |(0.75, -0.5)|; it is not part of the total.
    ASSERT_TRUE(e.result.terms.count("motion_length")) << name;
    EXPECT_NEAR(e.result.terms.at("motion_length"), std::hypot(0.75, 0.5), 1e-6) << name;
  }
  MotionLossSample still = s;
  const Eval z = run(preset("rccd"), {still}, torch::zeros({1, 2, 16, 16}), g, 20);
  EXPECT_DOUBLE_EQ(z.result.terms.at("motion_length"), 0.0);  // zero motion reads 0
}

TEST(MotionLoss, PenaltyWarmupTrainsWithL1FirstThenThePenalty) {
  // loss.penalty_warmup_epochs = 2: epochs 1 and 2 are the same loss with the L1 penalty (scale 1 m),
  // epoch 3 on the configured one (Geman-McClure at scale 2 here, so that the scale is seen to return).
  const data::BevGrid g = small_grid();
  torch::manual_seed(11);
  MotionLossSample s;
  s.current = torch::rand({200, 3}) * 6 - 3;
  s.future = s.current + torch::tensor({1.5f, 0.5f, 0.f}) + torch::randn({200, 3}) * 0.1;
  s.past = s.current - torch::tensor({1.5f, 0.5f, 0.f});
  s.non_empty = torch::ones({16, 16});
  const torch::Tensor disp = torch::randn({1, 2, 16, 16}) * 0.3;
  MotionLossOptions gm = preset("multiframe_gm");
  gm.penalty.scale = 2.0;
  MotionLossOptions l1 = gm;
  l1.penalty.name = "l1";
  l1.penalty.scale = 1.0;
  MotionLossOptions warm = gm;
  warm.penalty_warmup_epochs = 2;
  for (int epoch : {1, 2}) EXPECT_DOUBLE_EQ(run(warm, {s}, disp, g, epoch).loss, run(l1, {s}, disp, g, epoch).loss);
  EXPECT_DOUBLE_EQ(run(warm, {s}, disp, g, 3).loss, run(gm, {s}, disp, g, 3).loss);
  EXPECT_GT(std::abs(run(gm, {s}, disp, g, 1).loss - run(l1, {s}, disp, g, 1).loss), 0.1);
}

TEST(MotionLoss, RobustPenaltiesResistOutliersBetterThanL2) {
  // One-parameter problem: the field translates every point by (tau, 0); the truth is tau = 1. Adding 10%
  // far outliers to the future frame moves L2's minimiser more than any robust penalty's.
  data::BevGrid g = small_grid();
  g.x_range = {-16, 16};
  g.y_range = {-16, 16};
  torch::manual_seed(9);
  const torch::Tensor cur = torch::rand({400, 3}) * 4 - 2;
  const torch::Tensor fut = cur + torch::tensor({1.f, 0.f, 0.f});
  const torch::Tensor outliers = torch::rand({40, 3}) * 2 + torch::tensor({8.f, 3.f, 0.f});
  auto minimiser = [&](const MotionLossOptions& o, const torch::Tensor& future) {
    double best_tau = 0, best = 1e30;
    for (int k = 0; k <= 300; ++k) {
      const double tau = -1.0 + 4.0 * k / 300.0;
      MotionLossSample s;
      s.current = cur;
      s.future = future;
      torch::Tensor disp = torch::zeros({1, 2, 32, 32});
      disp[0][0].fill_(tau);
      torch::NoGradGuard ng;
      const double v = motion_loss(disp, {s}, o, g, 1, 1).total.item<double>();
      if (v < best) best = v, best_tau = tau;
    }
    return best_tau;
  };
  const torch::Tensor dirty = torch::cat({fut, outliers});
  auto shift = [&](const std::string& name) {
    const MotionLossOptions o = preset(name);
    return std::abs(minimiser(o, dirty) - minimiser(o, fut));
  };
  const double l2 = shift("chamfer_l2");
  EXPECT_GT(l2, 0.05);
  for (const std::string name : {"chamfer_l1", "chamfer_wl", "chamfer_gm"}) EXPECT_LT(shift(name), l2) << name;
  MotionLossOptions barron = preset("chamfer_l2");
  barron.penalty.name = "barron";
  barron.penalty.alpha = 0.0;
  EXPECT_LT(std::abs(minimiser(barron, dirty) - minimiser(barron, fut)), l2);
}

TEST(MotionLoss, EmptyFramesAreCountedSkipsNotNaN) {
  const data::BevGrid g = small_grid();
  MotionLossSample ok = random_sample(40, 1), no_future = random_sample(40, 2);
  no_future.future = torch::zeros({0, 3});
  const torch::Tensor disp = 0.1 * torch::ones({2, 2, 16, 16});
  for (const std::string name : {"rccd_smooth", "ccd_cvpr", "chamfer_l2"}) {
    const Eval e = run(preset(name), {ok, no_future}, disp, g, 20);
    EXPECT_TRUE(std::isfinite(e.loss)) << name;
    EXPECT_EQ(e.result.skipped_samples, 1) << name;
    EXPECT_TRUE(torch::isfinite(e.grad).all().item<bool>()) << name;
    // All samples empty: a zero loss that still backpropagates (zeros), never 0/0.
    const Eval z = run(preset(name), {no_future, no_future}, disp, g, 20);
    EXPECT_EQ(z.result.skipped_samples, 2);
    EXPECT_TRUE(std::isfinite(z.loss));
  }
  // The paper combination keeps the static term of a sample whose FG frames are missing (fix of Q15).
  MotionLossOptions o = preset("rccd_smooth");
  const Eval only_static = run(o, {no_future}, disp.narrow(0, 0, 1), g, 20);
  EXPECT_GT(only_static.loss, 0.0);
  EXPECT_EQ(only_static.result.terms.count("static"), 1u);
}

TEST(MotionLoss, NonFiniteInputIsAnError) {
  const data::BevGrid g = small_grid();
  MotionLossSample s = random_sample(20, 3);
  s.current[0][1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(motion_loss(torch::zeros({1, 2, 16, 16}), {s}, preset("rccd"), g, 1, 1), InputError);
  MotionLossSample t = random_sample(20, 4);
  torch::Tensor disp = torch::zeros({1, 2, 16, 16});
  disp[0][0][3][3] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(motion_loss(disp, {t}, preset("rccd"), g, 1, 1), InputError);
  EXPECT_THROW(motion_loss(torch::zeros({1, 2, 8, 8}), {t}, preset("rccd"), g, 1, 1), InputError);
}

TEST(MotionLoss, StaticTermSkipsPointsInForegroundCells) {
  const data::BevGrid g = small_grid();
  MotionLossSample s;
  s.current = torch::tensor({{0.5f, 0.5f, 0.f}, {0.6f, 0.4f, 0.f}});
  s.future = s.current.clone();
  s.past = s.current.clone();
  // One static point shares the FG cell (8, 8): excluded; the other sits in cell (2, 3).
  s.static_points = torch::tensor({{0.2f, 0.9f, -1.f}, {-5.5f, -4.5f, -1.f}});
  torch::Tensor disp = torch::zeros({1, 2, 16, 16});
  disp[0][0][2][3] = 0.3;
  disp[0][1][2][3] = -0.1;
  disp[0][0][8][8] = 5.0;  // would dominate if the FG-cell point were counted
  MotionLossOptions o = preset("chamfer_l1");
  o.static_weight = 1.0;
  const Eval e = run(o, {s}, disp, g, 1);
  EXPECT_NEAR(e.result.terms.at("static"), 0.4, 1e-6);
}

TEST(MotionLoss, SmoothnessValueOnAHandExample) {
  // Two points in different cells, k = 1: each one's neighbour is the other; |f0 - f1|_1 = 0.5 + 0.25.
  data::BevGrid g = small_grid();
  MotionLossSample s;
  s.current = torch::tensor({{0.5f, 0.5f, 0.f}, {1.5f, 0.5f, 0.f}});
  s.future = s.current.clone();
  s.past = s.current.clone();
  torch::Tensor disp = torch::zeros({1, 2, 16, 16});
  disp[0][0][9][8] = 0.5;
  disp[0][1][9][8] = 0.25;
  MotionLossOptions o = preset("rccd_smooth");
  o.smooth_k = 1;
  const Eval e = run(o, {s}, disp, g, 1);
  EXPECT_NEAR(e.result.terms.at("smooth"), 0.75, 1e-6);
  o.smooth_radius = 0.5;  // the neighbour is 1 m away: no neighbours, no smoothness term
  const Eval r = run(o, {s}, disp, g, 1);
  EXPECT_EQ(r.result.terms.count("smooth"), 0u);
}

// The GPU path's neighbour search (exact brute force on disp's device) gives the KD-tree's loss and
// gradient for every preset, at and after the confidence warm-up, with duplicate points in the cloud (the
// smoothness term's self-removal) and a sample without future points.
TEST(MotionLoss, DenseNeighbourSearchGivesTheKdTreeLoss) {
  const data::BevGrid g = small_grid();
  MotionLossSample dup = random_sample(50, 21);
  dup.current = torch::cat({dup.current, dup.current.narrow(0, 0, 6)});
  MotionLossSample no_future = random_sample(30, 23);
  no_future.future = torch::zeros({0, 3});
  const std::vector<MotionLossSample> batch = {random_sample(60, 11), dup, no_future, random_sample(45, 12)};
  torch::manual_seed(9);
  const torch::Tensor disp0 = 0.3 * torch::randn({4, 2, 16, 16});
  for (const auto& name : loss_presets().names()) {
    MotionLossOptions o = preset(name);
    if (o.smooth_weight > 0) o.smooth_radius = 2.0;  // the radius cut too
    for (int epoch : {1, 5}) {
      double value[2];
      torch::Tensor grad[2];
      int i = 0;
      for (auto search : {NeighbourSearch::kKdTree, NeighbourSearch::kDense}) {
        const torch::Tensor disp = disp0.clone().requires_grad_(true);
        LossResult r = motion_loss(disp, batch, o, g, epoch, 2, search);
        r.total.backward();
        value[i] = r.total.item<double>();
        grad[i++] = disp.grad();
      }
      EXPECT_NEAR(value[1], value[0], 1e-6 * std::abs(value[0]) + 1e-7) << name << " epoch " << epoch;
      EXPECT_TRUE(torch::allclose(grad[1], grad[0], 1e-5, 1e-7)) << name << " epoch " << epoch << ": max diff "
                                                                  << (grad[1] - grad[0]).abs().max().item<double>();
    }
  }
}

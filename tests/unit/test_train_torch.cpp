// The training methods as components: the registry against the config catalogue, which points supervise
// each method (unit level, on hand-made samples), and MotionNet's losses against a hand computation.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "config/experiment.hpp"
#include "config/methods.hpp"
#include "config/models.hpp"
#include "loss/penalty.hpp"
#include "model/networks.hpp"
#include "data/labels.hpp"
#include "support/testing.hpp"
#include "train/method.hpp"
#include "train/methods/methods.hpp"
#include "train/trainer.hpp"
#include "train/stage.hpp"
#include "train/supervision.hpp"

using namespace motionlab;
using train::method;
namespace fs = std::filesystem;

// config::identify() leaves the PreSegNet schedule out of the run id of methods without that stage, and the
// config's method choices come from the catalogue: every catalogue name has an implementation and back.
TEST(MethodRegistry, TheCatalogueAndTheImplementationsHoldTheSameMethods) {
  const auto names = config::method_catalog().names();
  EXPECT_EQ(names, train::method_names());
  ASSERT_GE(names.size(), 6u);
  for (const auto& n : names) {
    EXPECT_NO_THROW((void)method(n)) << n;
    const bool stage = n == "weakmotion_fb" || n == "weakmotion_cvpr";
    EXPECT_EQ(config::method_has_presegnet_stage(n), stage) << n;
  }
  EXPECT_FALSE(config::method_has_presegnet_stage("no_such_method"));
  EXPECT_THROW((void)method("no_such_method"), InputError);
}

// Penalties and networks the same way: the names a config may give (checked torch-free) are the names
// that have an implementation, and back; the zero-motion warning reads each penalty's `bounded`.
TEST(MethodRegistry, ThePenaltyAndModelCataloguesHoldTheirImplementations) {
  EXPECT_EQ(loss::penalty_catalog().names(), loss::penalties().names());
  EXPECT_EQ(config::model_catalog().names(), model::models().names());
  ASSERT_GE(loss::penalty_catalog().names().size(), 6u);
  ASSERT_GE(config::model_catalog().names().size(), 4u);
  const auto bounded = [](const std::string& name, double alpha) {
    loss::PenaltyOptions o;
    o.name = name, o.alpha = alpha;
    return loss::penalty_catalog().get(name).bounded(o);
  };
  EXPECT_FALSE(bounded("l1", -2));
  EXPECT_FALSE(bounded("l2", -2));
  EXPECT_TRUE(bounded("geman_mcclure", -2));
  EXPECT_TRUE(bounded("welsch_leclerc", -2));
  EXPECT_TRUE(bounded("barron", -2));   // Geman-McClure's shape
  EXPECT_FALSE(bounded("barron", 1));   // Charbonnier
  EXPECT_FALSE(bounded("cauchy", -2));  // log(1 + s / 2) grows without bound
  // The warning names the L1 start for a bounded penalty only.
  loss::MotionLossOptions o;
  const train::Terms stuck{{"motion_length", 0.001}};
  EXPECT_NE(train::zero_motion_warning(o, 3, stuck).find("penalty_warmup_epochs: 2"), std::string::npos);
  o.penalty.name = "cauchy";
  EXPECT_EQ(train::zero_motion_warning(o, 3, stuck).find("penalty_warmup_epochs"), std::string::npos);
}

TEST(MethodRegistry, EachMethodTrainsItsNetworksAndRefusesOthers) {
  config::ExperimentConfig cfg;
  auto net = [&cfg](const std::string& m, const std::string& model) {
    cfg.method = m, cfg.model.name = model;
    return method(m).network(cfg);
  };
  EXPECT_EQ(net("weakmotion_fb", "selfmotionnet"), "selfmotionnet");  // FB without the seg head (Table 6)
  EXPECT_EQ(net("motionnet", "motionnet"), "motionnet");
  EXPECT_THROW(net("selfmotion_ng", "weakmotionnet"), InputError);
  EXPECT_THROW(net("raw_points", "presegnet"), InputError);
  EXPECT_THROW(net("motionnet", "weakmotionnet"), InputError);
  EXPECT_TRUE(method("weakmotion_ng").trains_seg_head(cfg, "weakmotionnet"));
  EXPECT_FALSE(method("weakmotion_fb").trains_seg_head(cfg, "selfmotionnet"));
  EXPECT_FALSE(method("motionnet").trains_seg_head(cfg, "motionnet"));
}

namespace {

// A sample whose three keyframes hold 8 points: points 0-2 ground, 3-4 FG, 5-7 BG above the ground.
train::Sample hand_sample() {
  train::Sample s;
  s.entry.name = "0_5";
  for (auto& f : s.record.frames) {
    f.present = f.labelled = f.ground_found = true;
    f.token = "tok";
    f.n_raw = 8;
    for (int i = 0; i < 8; ++i) {
      f.xyz.insert(f.xyz.end(), {float(i), 0.0f, i < 3 ? -1.7f : 0.0f});
      f.ground.push_back(i < 3);
      f.fgbg.push_back(i == 3 || i == 4 ? data::kFg : data::kBg);
      f.rank.push_back(std::uint32_t(i));
    }
  }
  return s;
}

std::vector<std::uint8_t> bits(std::initializer_list<int> v) { return {v.begin(), v.end()}; }

}  // namespace

TEST(MethodSupervision, NonGroundMethodsNeverSeeAGroundPointAndReadNoLabel) {
  train::Context c;
  train::Sample s = hand_sample();
  for (const char* m : {"weakmotion_ng", "selfmotion_ng"}) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(method(m).motion_points(c, s, k), bits({0, 0, 0, 1, 1, 1, 1, 1})) << m;
    EXPECT_EQ(*method(m).static_points(c, s), bits({1, 1, 1, 0, 0, 0, 0, 0})) << m;
  }
  // No label is read: other FG/BG labels (or none) give the same supervision.
  train::Sample unlabelled = hand_sample();
  for (auto& f : unlabelled.record.frames) f.labelled = false, std::fill(f.fgbg.begin(), f.fgbg.end(), 0);
  EXPECT_EQ(method("selfmotion_ng").motion_points(c, unlabelled, 1), method("selfmotion_ng").motion_points(c, s, 1));
  // A frame whose ground plane was not found has no static term points.
  s.record.frames[1].ground_found = false;
  EXPECT_EQ(*method("weakmotion_ng").static_points(c, s), bits({0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_DOUBLE_EQ(method("selfmotion_ng").motion_weight(c), 1.0);
  EXPECT_DOUBLE_EQ(method("weakmotion_ng").motion_weight(c), c.cfg.train.beta2);
}

TEST(MethodSupervision, ForegroundMethodsUseGtMasksAtFullLabelsAndPreSegNetsOtherwise) {
  for (const char* m : {"weakmotion_fb", "weakmotion_cvpr"}) {
    train::Context c;
    c.cfg.data.annotation_ratio = 1.0;
    const train::Sample s = hand_sample();
    // 100 %: no PreSegNet stage runs (nothing is written), the GT FG labels supervise.
    const auto dir = std::filesystem::temp_directory_path() / ("motionlab_fb_" + std::to_string(::getpid()));
    EXPECT_TRUE(method(m).before_motion(c, {dir, false, nullptr})) << m;
    EXPECT_FALSE(std::filesystem::exists(dir)) << m;
    EXPECT_TRUE(c.predicted_fg.empty());
    EXPECT_EQ(method(m).motion_points(c, s, 0), bits({0, 0, 0, 1, 1, 0, 0, 0})) << m;
    EXPECT_EQ(*method(m).static_points(c, s), bits({1, 1, 1, 0, 0, 1, 1, 1})) << m;
    // Partial labels: PreSegNet's predicted masks replace the GT ones, frame by frame.
    c.predicted_fg[s.entry.name] = {bits({1, 0, 0, 0, 0, 0, 0, 0}), bits({0, 1, 0, 0, 0, 0, 0, 1}), bits({0, 0, 0, 0, 0, 0, 0, 0})};
    EXPECT_EQ(method(m).motion_points(c, s, 0), bits({1, 0, 0, 0, 0, 0, 0, 0})) << m;
    EXPECT_EQ(method(m).motion_points(c, s, 1), bits({0, 1, 0, 0, 0, 0, 0, 1})) << m;
    EXPECT_EQ(*method(m).static_points(c, s), bits({1, 0, 1, 1, 1, 1, 1, 0})) << m;
  }
}

TEST(MethodSupervision, RawPointsUseEveryPointAndNoStaticTerm) {
  train::Context c;
  const train::Sample s = hand_sample();
  for (int k = 0; k < 3; ++k) EXPECT_EQ(method("raw_points").motion_points(c, s, k), std::vector<std::uint8_t>(8, 1));
  EXPECT_FALSE(method("raw_points").static_points(c, s).has_value());
}

TEST(MethodSupervision, PartialLabelsFollowTheRanksOfTheAnnotatedFrames) {
  train::Context c;
  c.cfg.data.annotation_ratio = 0.25;  // 2 of the 8 raw points
  const train::Sample s = hand_sample();
  const auto& f = s.frame(1);
  EXPECT_EQ(train::partial_label(c, f, 0), data::kUnannotated);  // the frame is not annotated
  c.annotated.insert("tok");
  EXPECT_EQ(train::partial_label(c, f, 0), data::kBg);
  EXPECT_EQ(train::partial_label(c, f, 1), data::kBg);
  EXPECT_EQ(train::partial_label(c, f, 3), data::kUnannotated);  // rank 3 >= 2
  const auto ss = train::seg_sample(c, f, 100, 7, 0.5);
  EXPECT_EQ(ss.points.size(0), 8);
  EXPECT_DOUBLE_EQ(ss.weight, 0.5);
  EXPECT_EQ(train::seg_sample(c, f, 3, 7, 1.0).points.size(0), 3);  // the cap
}

// MotionNet's three losses on a 1 x 2 x 2 x 2 batch against a hand computation of the spec's formulas.
TEST(MotionNetLoss, MatchesAHandComputation) {
  const std::int64_t S = 2, H = 2, W = 2;
  train::Context c;
  train::Batch b;
  b.gt_disp = torch::zeros({1, S, H, W, 2});
  b.gt_valid = torch::ones({1, S, H, W});
  b.gt_category = torch::zeros({1, H, W, 5});
  b.non_empty = torch::zeros({1, H, W});
  auto gd = b.gt_disp.accessor<float, 5>();
  gd[0][0][0][0][0] = 0.5f, gd[0][1][0][0][0] = 1.0f;  // cell (0,0): a vehicle moving along x
  b.gt_category[0][0][0][1] = 1.0f, b.non_empty[0][0][0] = 1.0f;
  b.gt_category[0][0][1][0] = 1.0f, b.non_empty[0][0][1] = 1.0f;  // cell (0,1): static background
  b.gt_valid[0][1][1][1] = 0.0f;                                    // (1,1) at sweep 2: invalid
  model::NetOutput out;
  torch::manual_seed(3);
  out.offsets = torch::randn({1, 2 * S, H, W});
  out.cell_class = torch::randn({1, 5, H, W});
  out.state = torch::randn({1, 2, H, W});
  train::Terms terms;
  const double total = method("motionnet").loss(c, out, b, 1, terms).item<double>();

  auto sl1 = [](double d) { return std::abs(d) < 1 ? 0.5 * d * d : std::abs(d) - 0.5; };
  auto o = out.offsets.accessor<float, 4>();
  auto cc = out.cell_class.accessor<float, 4>();
  auto st = out.state.accessor<float, 4>();
  double disp = 0, valid = 0, cls = 0, state = 0, cells = 0;
  for (int i = 0; i < H; ++i)
    for (int j = 0; j < W; ++j) {
      const bool fg = i == 0 && j == 0;
      const double w = fg ? 1.0 : 0.005;
      double cum[2] = {0, 0};
      for (int t = 0; t < S; ++t) {
        for (int a = 0; a < 2; ++a) cum[a] += o[0][2 * t + a][i][j];
        if (i == 1 && j == 1 && t == 1) continue;
        valid += 1;
        disp += w * (sl1(cum[0] - gd[0][t][i][j][0]) + sl1(cum[1] - gd[0][t][i][j][1]));
      }
      if (!(i == 0 && (j == 0 || j == 1))) continue;  // non-empty cells only
      cells += 1;
      double z = 0;
      for (int q = 0; q < 5; ++q) z += std::exp(double(cc[0][q][i][j]));
      cls -= w * (double(cc[0][fg ? 1 : 0][i][j]) - std::log(z));
      const double zs = std::exp(double(st[0][0][i][j])) + std::exp(double(st[0][1][i][j]));
      state -= (fg ? 1.0 : 0.005) * (double(st[0][fg ? 1 : 0][i][j]) - std::log(zs));
    }
  EXPECT_NEAR(terms["disp"], disp / valid, 1e-5);
  EXPECT_NEAR(terms["cls"], cls / cells, 1e-5);
  EXPECT_NEAR(terms["state"], state / cells, 1e-5);
  EXPECT_NEAR(total, disp / valid + cls / cells + state / cells, 1e-5);
  // No valid cell: the batch is skipped (undefined loss, no optimizer step).
  b.gt_valid.zero_();
  EXPECT_FALSE(method("motionnet").loss(c, out, b, 1, terms).defined());
}

// MotionNet's evaluation output: the 1 s displacement, zeroed where the state head says static, halved
// for the protocol's 0.5 s input; the FG/BG logits are (bg, best non-bg class).
TEST(MotionNetLoss, EvalOutputIsTheOneSecondDisplacementOfMovingCells) {
  train::Context c;
  model::NetOutput out;
  out.offsets = torch::ones({1, 4, 1, 2});  // 2 sweeps of (1, 1) offsets: D_1s = (2, 2)
  out.state = torch::tensor({0.0f, 1.0f, 1.0f, 0.0f}).view({1, 2, 1, 2});  // cell 0 moving, cell 1 static
  out.fgbg = torch::zeros({1, 2, 1, 2});
  const auto e = method("motionnet").eval_output(c, out, 0);
  EXPECT_TRUE(torch::equal(e.disp, torch::tensor({1.0f, 0.0f, 1.0f, 0.0f}).view({2, 1, 2})));
  model::ModelOptions mo;
  mo.width = 0.125, mo.grid_h = mo.grid_w = 16, mo.height_channels = 4, mo.future_steps = 4;
  auto net = model::make_network("motionnet", mo);
  net->eval();
  torch::NoGradGuard ng;
  const auto y = net->forward(torch::zeros({1, 5, 16, 16, 4}));
  EXPECT_EQ(y.offsets.sizes(), (std::vector<std::int64_t>{1, 8, 16, 16}));
  EXPECT_TRUE(torch::allclose(y.disp, model::cumulative_displacement(y.offsets).select(1, 1)));
  EXPECT_TRUE(torch::allclose(y.fgbg.select(1, 1), std::get<0>(y.cell_class.narrow(1, 1, 4).max(1))));
}

// The log's zero-motion warning (train/stage.hpp): from the third epoch after the penalty warm-up, a mean
// predicted motion below kZeroMotionLength warns, naming the L1 start only where a bounded penalty trains
// without one; a moving network, an early epoch, or a stage without the term (PreSegNet) does not.
TEST(ZeroMotionWarning, WarnsForANetworkAtZeroMotionAndNamesTheCureWhereThereIsOne) {
  loss::MotionLossOptions o;
  o.penalty.name = "geman_mcclure";
  const train::Terms stuck{{"motion", 0.7}, {"motion_length", 0.0011}};
  const train::Terms moving{{"motion", 0.7}, {"motion_length", 0.35}};
  const train::Terms edge{{"motion_length", train::kZeroMotionLength}};
  EXPECT_EQ(train::zero_motion_warning(o, 2, stuck), "");
  const std::string w = train::zero_motion_warning(o, 3, stuck);
  EXPECT_NE(w.find("motion epoch 3"), std::string::npos) << w;
  EXPECT_NE(w.find("0.0011 m per 0.5 s"), std::string::npos) << w;
  EXPECT_NE(w.find("loss.penalty_warmup_epochs: 2"), std::string::npos) << w;
  EXPECT_EQ(train::zero_motion_warning(o, 3, moving), "");
  EXPECT_EQ(train::zero_motion_warning(o, 3, edge), "");  // below the threshold, not at it
  EXPECT_EQ(train::zero_motion_warning(o, 30, {{"cls", 0.1}}), "");
  o.penalty_warmup_epochs = 2;  // the warm-up's epochs do not count, and the cure is already applied
  EXPECT_EQ(train::zero_motion_warning(o, 4, stuck), "");
  const std::string after = train::zero_motion_warning(o, 5, stuck);
  EXPECT_NE(after.find("zero motion"), std::string::npos) << after;
  EXPECT_EQ(after.find("penalty_warmup_epochs"), std::string::npos) << after;
  o.penalty_warmup_epochs = 0;
  o.penalty.name = "l1";  // an unbounded penalty: the warning without the GM advice
  const std::string l1 = train::zero_motion_warning(o, 3, stuck);
  EXPECT_FALSE(l1.empty());
  EXPECT_EQ(l1.find("penalty_warmup_epochs"), std::string::npos) << l1;
}

namespace {
// The throwaway method of the extension test: WeakMotion-NG's points at half the motion weight.
class HalfWeightNonGround : public train::methods::NonGround {
 public:
  double motion_weight(const train::Context&) const override { return 0.5; }
};
}  // namespace

// A method added from outside the tree (docs/extending.md, "What a change touches"): register_method puts it
// in the catalogue the config checks and beside the built-in implementations, so a config names it, its run
// id is its own, `check_experiment` passes, and it trains and is evaluated through the same run folder as a
// built-in method.
TEST(MethodRegistry, AMethodRegisteredFromOutsideTheTreeTrainsLikeABuiltInOne) {
  const config::MethodTraits traits{{"selfmotionnet"}, false};
  train::register_method("throwaway_ng", "a test's method: non-ground points at half the motion weight", traits,
                         std::make_shared<HalfWeightNonGround>());
  EXPECT_THROW(train::register_method("throwaway_ng", "again", traits, std::make_shared<HalfWeightNonGround>()), std::logic_error);
  EXPECT_EQ(config::method_catalog().names(), train::method_names());
  test::TempDir d;
  ASSERT_EQ(test::prepare_tiny_cache(d / "cache").exit_code, 0);
  const auto base = test::source_dir() / "experiments/tiny/selfmotion_ng.yaml";
  const std::vector<std::string> where{"data.dataset=" + test::synth_fixture().string(), "runtime.cache_dir=" + (d / "cache").string(),
                                       "runtime.runs_dir=" + (d / "runs").string(), "runtime.threads=2", "train.epochs=1"};
  auto args = where;
  args.push_back("method=throwaway_ng");
  const auto exp = config::resolve_experiment(base, args);
  EXPECT_EQ(exp.config.method, "throwaway_ng");
  EXPECT_NE(exp.run_id, config::resolve_experiment(base, where).run_id);
  EXPECT_NO_THROW(train::check_experiment(exp));
  train::TrainOptions o;
  o.progress = false;
  const auto r = train::train_run(exp, o);
  EXPECT_EQ(r.state, "done");
  EXPECT_TRUE(r.metrics.contains("slow")) << r.metrics.dump();
  EXPECT_TRUE(fs::exists(d / "runs" / exp.run_id / "metrics.json"));
  // A misspelling of it is refused by the config layer with the closest name.
  args.back() = "method=throwaway_nq";
  EXPECT_NE(test::input_error_of([&] { (void)config::resolve_experiment(base, args); }).find("did you mean 'throwaway_ng'?"),
            std::string::npos);
}

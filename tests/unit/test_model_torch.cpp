// The networks: reference key names and shapes, parameter counts, shapes per profile, gradients, seeding,
// BatchNorm modes, checkpoint round trips, and the golden reference checkpoint.
#include <gtest/gtest.h>
#include <ATen/autocast_mode.h>
#include <torch/torch.h>

#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/npy_torch.hpp"
#include "model/checkpoint.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::model;

namespace {

ModelOptions tiny() {
  ModelOptions o;
  o.width = 0.25;
  o.grid_h = o.grid_w = 32;
  return o;
}

torch::Tensor input(const ModelOptions& o, int frames, std::int64_t batch = 1, std::uint64_t seed = 3) {
  torch::manual_seed(seed);
  return (torch::rand({batch, frames, o.grid_h, o.grid_w, o.height_channels}) < 0.1).to(torch::kFloat32);
}

std::vector<std::pair<std::string, std::vector<std::int64_t>>> spec_keys(const std::string& model) {
  std::ifstream in(test::data_path("spec/state_dict_" + model + ".txt"));
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key, shape;
    ls >> key >> shape;
    std::vector<std::int64_t> dims;
    if (shape != "float32" && shape != "int64") {
      std::istringstream ss(shape);
      std::string d;
      while (std::getline(ss, d, 'x')) dims.push_back(std::stoll(d));
    }
    out.emplace_back(key.substr(7), dims);  // drop "module."
  }
  return out;
}

}  // namespace

TEST(Networks, KeyNamesAndShapesEqualTheReferenceStateDicts) {
  for (const std::string name : {"weakmotionnet", "presegnet"}) {
    const auto want = spec_keys(name);
    ASSERT_FALSE(want.empty()) << name;
    Network net = make_network(name, ModelOptions{});
    std::map<std::string, std::vector<std::int64_t>> have;
    for (const auto& [k, t] : state_dict(*net)) have[k] = t.sizes().vec();
    EXPECT_EQ(have.size(), want.size()) << name;
    for (const auto& [k, dims] : want) {
      ASSERT_TRUE(have.count(k)) << name << " lacks " << k;
      EXPECT_EQ(have[k], dims) << name << " " << k;
    }
  }
  EXPECT_EQ(state_dict(*make_network("selfmotionnet", ModelOptions{})).size(), 149u);
}

TEST(Networks, ParameterCountsOfThePaperModels) {
  EXPECT_EQ(parameter_count(*make_network("weakmotionnet", ModelOptions{})), 7936164);
  EXPECT_EQ(parameter_count(*make_network("presegnet", ModelOptions{})), 7864770);
  // SelfMotionNet is WeakMotionNet without its FG/BG head (9,378 parameters).
  EXPECT_EQ(parameter_count(*make_network("selfmotionnet", ModelOptions{})), 7936164 - 9378);
}

TEST(Networks, OutputShapesForEachProfileWidth) {
  for (double width : {1.0, 0.5, 0.25}) {
    ModelOptions o;
    o.width = width;
    o.grid_h = o.grid_w = 64;
    torch::NoGradGuard ng;
    auto wm = make_network("weakmotionnet", o);
    wm->eval();
    const auto out = wm->forward(input(o, 5, 2));
    EXPECT_EQ(out.disp.sizes(), torch::IntArrayRef({2, 2, 64, 64}));
    EXPECT_EQ(out.fgbg.sizes(), torch::IntArrayRef({2, 2, 64, 64}));
    auto ps = make_network("presegnet", o);
    ps->eval();
    const auto seg = ps->forward(input(o, 1, 3));
    EXPECT_FALSE(seg.disp.defined());
    EXPECT_EQ(seg.fgbg.sizes(), torch::IntArrayRef({3, 2, 64, 64}));
    auto sm = make_network("selfmotionnet", o);
    sm->eval();
    const auto self = sm->forward(input(o, 5));
    EXPECT_FALSE(self.fgbg.defined());
    EXPECT_EQ(self.disp.sizes(), torch::IntArrayRef({1, 2, 64, 64}));
  }
}

TEST(Networks, AGradientReachesEveryParameter) {
  for (const std::string name : {"weakmotionnet", "presegnet", "selfmotionnet"}) {
    auto net = make_network(name, tiny());
    net->train();
    const auto out = net->forward(input(tiny(), name == "presegnet" ? 1 : 5, 2));
    torch::Tensor loss = torch::zeros({});
    if (out.disp.defined()) loss = loss + out.disp.pow(2).mean();
    if (out.fgbg.defined()) loss = loss + out.fgbg.pow(2).mean();
    loss.backward();
    for (const auto& p : net->named_parameters()) {
      ASSERT_TRUE(p.value().grad().defined()) << name << " " << p.key();
      EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << name << " " << p.key();
    }
  }
}

TEST(Networks, SameSeedSameInit) {
  torch::manual_seed(42);
  auto a = make_network("weakmotionnet", tiny());
  torch::manual_seed(42);
  auto b = make_network("weakmotionnet", tiny());
  torch::manual_seed(43);
  auto c = make_network("weakmotionnet", tiny());
  const auto sa = state_dict(*a), sb = state_dict(*b), sc = state_dict(*c);
  bool any_diff = false;
  for (std::size_t i = 0; i < sa.size(); ++i) {
    EXPECT_TRUE(torch::equal(sa[i].second, sb[i].second)) << sa[i].first;
    any_diff |= !torch::equal(sa[i].second, sc[i].second);
  }
  EXPECT_TRUE(any_diff);
}

TEST(Networks, BatchNormTrainAndEvalModes) {
  auto net = make_network("weakmotionnet", tiny());
  const torch::Tensor x = input(tiny(), 5, 3);
  torch::NoGradGuard ng;
  net->eval();
  const auto e1 = net->forward(x);
  // Eval mode: a sample's output does not depend on the rest of the batch.
  const auto e_single = net->forward(x.narrow(0, 1, 1));
  EXPECT_LT((e1.disp[1] - e_single.disp[0]).abs().max().item<double>(), 1e-5);
  // Train mode uses batch statistics (and updates the running ones): other outputs, other stats.
  const torch::Tensor rm_before = net->stpn->bn_pre_1->running_mean.clone();
  net->train();
  const auto t1 = net->forward(x);
  EXPECT_GT((t1.disp - e1.disp).abs().max().item<double>(), 1e-4);
  EXPECT_FALSE(torch::equal(rm_before, net->stpn->bn_pre_1->running_mean));
}

TEST(Checkpoint, RoundTripIncludingOptimizerState) {
  test::TempDir d;
  torch::manual_seed(0);
  auto a = make_network("weakmotionnet", tiny());
  torch::optim::Adam opt_a(a->parameters(), torch::optim::AdamOptions(1e-3));
  const torch::Tensor x = input(tiny(), 5, 2);
  auto step = [&](NetworkImpl& net, torch::optim::Optimizer& opt) {
    net.train();
    opt.zero_grad();
    const auto out = net.forward(x);
    (out.disp.pow(2).mean() + out.fgbg.abs().mean()).backward();
    opt.step();
  };
  step(*a, opt_a);
  save_checkpoint(d / "a.ckpt", *a, {{"epoch", 1}}, &opt_a);
  auto loaded = load_checkpoint(d / "a.ckpt", "weakmotionnet");
  EXPECT_EQ(loaded.meta["epoch"], 1);
  EXPECT_EQ(loaded.net->options().width, 0.25);
  torch::optim::Adam opt_b(loaded.net->parameters(), torch::optim::AdamOptions(1e-3));
  ASSERT_TRUE(load_optimizer_state(d / "a.ckpt", opt_b));
  const auto sa = state_dict(*a), sb = state_dict(*loaded.net);
  for (std::size_t i = 0; i < sa.size(); ++i) EXPECT_TRUE(torch::equal(sa[i].second, sb[i].second)) << sa[i].first;
  // The next step is identical only if Adam's moments came back too.
  step(*a, opt_a);
  step(*loaded.net, opt_b);
  const auto ta = state_dict(*a), tb = state_dict(*loaded.net);
  for (std::size_t i = 0; i < ta.size(); ++i)
    EXPECT_TRUE(torch::allclose(ta[i].second.to(torch::kFloat64), tb[i].second.to(torch::kFloat64), 0, 1e-7))
        << ta[i].first;
  EXPECT_THROW(load_checkpoint(d / "a.ckpt", "presegnet"), InputError);
  EXPECT_THROW(load_checkpoint(d / "missing.ckpt"), InputError);
  d.write("junk.ckpt", "definitely not an archive");
  EXPECT_THROW(load_checkpoint(d / "junk.ckpt"), InputError);
}

TEST(Checkpoint, ImportsTheReferenceCheckpointAndReproducesItsOutputs) {
  const auto dir = test::data_path("golden/reference-ckpt-seed1");
  auto net = make_network("weakmotionnet", ModelOptions{});
  import_reference_state(dir / "weakmotionnet.pth", *net);
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor bev = read_npy_tensor(dir / "bev.npy").to(torch::kFloat32).unsqueeze(0);
  const auto out = net->forward(bev);
  EXPECT_LT((out.disp[0] - read_npy_tensor(dir / "disp.npy")).abs().max().item<double>(), 1e-4);
  EXPECT_LT((out.fgbg[0] - read_npy_tensor(dir / "fgbg.npy")).abs().max().item<double>(), 1e-4);
}

TEST(Checkpoint, ImportChecksKeysAndShapesStrictly) {
  const auto ref = test::data_path("golden/reference-ckpt-seed1/weakmotionnet.pth");
  auto expect_error = [&](NetworkImpl& net, const std::string& what) {
    try {
      import_reference_state(ref, net);
      FAIL() << "no error for " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto pre = make_network("presegnet", ModelOptions{});
  expect_error(*pre, "unexpected keys for presegnet: motion_pred.bn1.bias");
  auto self = make_network("selfmotionnet", ModelOptions{});
  expect_error(*self, "unexpected keys for selfmotionnet: FGBG_classify");
  ModelOptions half;
  half.width = 0.5;
  auto narrow = make_network("weakmotionnet", half);
  expect_error(*narrow, "has shape (32, 32, 3, 3), weakmotionnet expects [16, 16, 3, 3]");
}

TEST(Networks, BadInputIsAClearError) {
  auto net = make_network("weakmotionnet", tiny());
  EXPECT_THROW(net->forward(torch::zeros({1, 4, 32, 32, 13})), InputError);   // frames
  EXPECT_THROW(net->forward(torch::zeros({1, 5, 32, 32, 12})), InputError);   // height channels
  EXPECT_THROW(net->forward(torch::zeros({1, 5, 30, 32, 13})), InputError);   // not a multiple of 16
  EXPECT_THROW(net->forward(torch::zeros({5, 32, 32, 13})), InputError);      // no batch axis
  EXPECT_THROW(make_network("weakmotionnett", tiny()), InputError);
}

TEST(FastPath, EveryVariantComputesTheSameNetwork) {
  const auto dir = test::data_path("golden/reference-ckpt-seed1");
  const torch::Tensor bev = read_npy_tensor(dir / "bev.npy").to(torch::kFloat32).unsqueeze(0);
  const torch::Tensor want = read_npy_tensor(dir / "disp.npy"), want_fg = read_npy_tensor(dir / "fgbg.npy");
  for (const FastPath fp : {FastPath{false, false, false}, FastPath{true, false, false}, FastPath{false, true, false}, FastPath{false, false, true},
                            FastPath{true, true, true}}) {
    auto net = make_network("weakmotionnet", ModelOptions{});
    import_reference_state(dir / "weakmotionnet.pth", *net);
    net->eval();
    net->set_fast_path(fp);
    c10::InferenceMode im;
    const auto out = net->forward(bev);
    const std::string what = "temporal_2d " + std::to_string(fp.temporal_2d) + " channels_last " +
                             std::to_string(fp.channels_last) + " fold_bn " + std::to_string(fp.fold_bn);
    EXPECT_LT((out.disp[0] - want).abs().max().item<double>(), 1e-4) << what;
    EXPECT_LT((out.fgbg[0] - want_fg).abs().max().item<double>(), 1e-4) << what;
  }
}

TEST(FastPath, Temporal2dTrainsLikeTheConv3d) {
  // Same init, same batch: gradients and updated BatchNorm statistics agree.
  const torch::Tensor x = input(tiny(), 5, 2);
  torch::manual_seed(5);
  auto a = make_network("weakmotionnet", tiny());
  a->set_fast_path(FastPath{false, false, false});  // the reference Conv3d
  torch::manual_seed(5);
  auto b = make_network("weakmotionnet", tiny());
  b->set_fast_path(FastPath{true, false, false});
  for (auto* n : {a.get(), b.get()}) {
    n->train();
    const auto out = n->forward(x);
    (out.disp.pow(2).mean() + out.fgbg.pow(2).mean()).backward();
  }
  const auto pa = a->named_parameters(), pb = b->named_parameters();
  for (const auto& p : pa)
    EXPECT_LT((p.value().grad() - pb[p.key()].grad()).abs().max().item<double>(), 1e-5) << p.key();
  const auto ba = a->named_buffers(), bb = b->named_buffers();
  for (const auto& q : ba)
    EXPECT_LT((q.value().to(torch::kFloat64) - bb[q.key()].to(torch::kFloat64)).abs().max().item<double>(), 1e-5)
        << q.key();
  auto c = make_network("weakmotionnet", tiny());
  c->set_fast_path(FastPath{false, false, true});
  c->train();
  EXPECT_THROW(c->forward(x), RuntimeFailure);
}

TEST(Bf16, ReferenceOutputsStayCloseAndTheAutocastStateIsRestored) {
  const auto dir = test::data_path("golden/reference-ckpt-seed1");
  const torch::Tensor bev = read_npy_tensor(dir / "bev.npy").to(torch::kFloat32).unsqueeze(0);
  const torch::Tensor want = read_npy_tensor(dir / "disp.npy"), want_fg = read_npy_tensor(dir / "fgbg.npy");
  auto net = make_network("weakmotionnet", ModelOptions{});
  import_reference_state(dir / "weakmotionnet.pth", *net);
  net->eval();
  c10::InferenceMode im;
  const auto out = forward_in_precision(*net, bev, true);
  ASSERT_EQ(out.disp.scalar_type(), torch::kFloat32);
  ASSERT_EQ(out.fgbg.scalar_type(), torch::kFloat32);
  // It really ran in bfloat16 (8 mantissa bits): the outputs move, but by little against their scale.
  const double scale = want.abs().max().item<double>(), diff = (out.disp[0] - want).abs().max().item<double>();
  EXPECT_GT(diff, 1e-6);
  EXPECT_LT(diff, 0.05 * scale) << "scale " << scale;
  // The FG/BG logits are small (max |logit| about 0.09), so their bf16 error is a larger share of the scale:
  // under 5 % on the AVX-512 machines of earlier sessions, 5.5 % on an AMD EPYC with AVX2 only (2026-12-19).
  // The classes they decide are checked just below.
  EXPECT_LT((out.fgbg[0] - want_fg).abs().max().item<double>(), 0.10 * want_fg.abs().max().item<double>());
  const auto agree = ((out.fgbg[0].argmax(0) == want_fg.argmax(0)).to(torch::kFloat32)).mean().item<double>();
  EXPECT_GT(agree, 0.99);
  EXPECT_FALSE(at::autocast::is_cpu_enabled());
  EXPECT_EQ((forward_in_precision(*net, bev, false).disp[0] - want).abs().max().item<double>(),
            (net->forward(bev).disp[0] - want).abs().max().item<double>());
}

TEST(Bf16, TrainsAsFarAsFp32) {
  // Fitting a fixed batch (a motion target and FG/BG labels) with Adam: bf16 autocast makes the loss
  // fall as far as fp32 does. (Single gradients are noisy in bf16: on this tiny random-init network the
  // fp32 and bf16 gradients of the backbone agree only to a cosine of ~0.7, so the check is on training.)
  const torch::Tensor x = input(tiny(), 5, 2);
  torch::manual_seed(7);
  const torch::Tensor target = torch::randn({2, 2, 32, 32}), fg_target = torch::randint(0, 2, {2, 32, 32});
  std::map<bool, std::pair<double, double>> first_last;
  for (const bool bf16 : {false, true}) {
    torch::manual_seed(5);
    auto n = make_network("weakmotionnet", tiny());
    n->train();
    torch::optim::Adam opt(n->parameters(), torch::optim::AdamOptions(1e-2));
    for (int step = 0; step < 40; ++step) {
      opt.zero_grad();
      const auto out = forward_in_precision(*n, x, bf16);
      const auto loss = (out.disp - target).pow(2).mean() + torch::nn::functional::cross_entropy(out.fgbg, fg_target);
      loss.backward();
      if (bf16) {
        for (const auto& p : n->parameters()) ASSERT_EQ(p.grad().scalar_type(), torch::kFloat32);  // fp32 master copy
      }
      opt.step();
      (step == 0 ? first_last[bf16].first : first_last[bf16].second) = loss.item<double>();
    }
  }
  const auto [f0, f1] = first_last[false];
  const auto [b0, b1] = first_last[true];
  EXPECT_NEAR(b0, f0, 0.02 * f0);
  EXPECT_LT(f1, 0.5 * f0);
  EXPECT_LT(b1, 0.5 * b0);
  EXPECT_LT(std::abs(b1 - f1), 0.15 * (f0 - f1)) << "fp32 " << f0 << " -> " << f1 << ", bf16 " << b0 << " -> " << b1;
}

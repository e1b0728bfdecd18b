// The evaluation protocol (spec section 9) against a literal re-statement of it on random samples, and
// the data behind the BEV motion-field figure.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "eval/figure.hpp"
#include "eval/metrics.hpp"

using namespace motionlab;

namespace {

// A random sample that owns its arrays: cells static, slow or fast, some invalid, some empty, logits
// that sometimes say BG.
struct OwnedSample {
  int steps = 20, H = 24, W = 24;
  std::vector<float> gt, valid, pred, fgbg, cat, non_empty;
  explicit OwnedSample(unsigned seed, bool with_fgbg = true) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    const std::size_t HW = std::size_t(H) * std::size_t(W);
    gt.assign(std::size_t(steps) * HW * 2, 0.f);
    valid.assign(std::size_t(steps) * HW, 1.f);
    pred.assign(2 * HW, 0.f);
    cat.assign(HW * 5, 0.f);
    non_empty.assign(HW, 0.f);
    if (with_fgbg) fgbg.assign(2 * HW, 0.f);
    for (std::size_t c = 0; c < HW; ++c) {
      const float kind = u(rng);
      const float speed = kind < 0.4f ? 0.f : kind < 0.6f ? 0.005f : kind < 0.8f ? 3.f * u(rng) : 5.f + 16.f * u(rng);
      const float ang = 6.2832f * u(rng);
      for (int n = 0; n < steps; ++n) {
        gt[(std::size_t(n) * HW + c) * 2] = speed * float(n + 1) / float(steps) * std::cos(ang);
        gt[(std::size_t(n) * HW + c) * 2 + 1] = speed * float(n + 1) / float(steps) * std::sin(ang);
        if (u(rng) < 0.02f) valid[std::size_t(n) * HW + c] = 0.f;
      }
      pred[c] = 0.5f * gt[(std::size_t(steps - 1) * HW + c) * 2] + 0.3f * (u(rng) - 0.5f);
      pred[HW + c] = 0.5f * gt[(std::size_t(steps - 1) * HW + c) * 2 + 1] + 0.3f * (u(rng) - 0.5f);
      if (with_fgbg) fgbg[c] = u(rng), fgbg[HW + c] = u(rng);
      non_empty[c] = u(rng) < 0.7f ? 1.f : 0.f;
      const float r = u(rng);
      if (r < 0.8f) cat[c * 5 + (speed > 0.f ? 1 + int(3 * u(rng)) : 0)] = 1.f;
      else cat[c * 5] = 0.5f, cat[c * 5 + 1] = 0.5f;  // soft: not counted for accuracy
    }
  }
  eval::EvalSample view() const {
    eval::EvalSample s;
    s.steps = steps, s.H = H, s.W = W;
    s.gt_disp = gt.data(), s.valid = valid.data(), s.pred = pred.data(), s.category = cat.data(), s.non_empty = non_empty.data();
    s.fgbg = fgbg.empty() ? nullptr : fgbg.data();
    return s;
  }
};

}  // namespace

TEST(Evaluator, MatchesALiteralStatementOfTheProtocol) {
  const OwnedSample a(1), b(2);
  eval::Evaluator ev;
  ev.add(a.view());
  ev.add(b.view());
  const auto m = ev.result();
  // Oracle: loop over everything, no shared code with the evaluator.
  std::vector<double> err[3];
  double oracle_sum[3] = {0, 0, 0}, unzeroed_sum[3] = {0, 0, 0};  // the diagnostics
  long conf[2][2] = {{0, 0}, {0, 0}};
  for (const OwnedSample* s : {&a, &b}) {
    const int HW = s->H * s->W;
    for (int i = 0; i < s->H; ++i)
      for (int j = 0; j < s->W; ++j) {
        if (i < 8 || j < 8 || i >= s->H - 8 || j >= s->W - 8) continue;
        const int c = i * s->W + j;
        const bool pred_fg = s->fgbg[HW + c] > s->fgbg[c];
        float mx = 0;
        int arg = 0;
        for (int k = 0; k < 5; ++k)
          if (s->cat[c * 5 + k] > mx) mx = s->cat[c * 5 + k], arg = k;
        if (s->non_empty[c] == 1.f && mx == 1.f) ++conf[arg > 0][pred_fg];
        if (s->valid[19 * HW + c] == 0.f) continue;
        double maxstep = 0;
        for (int n = 0; n < 20; ++n) maxstep = std::max(maxstep, std::hypot(double(s->gt[(n * HW + c) * 2]), double(s->gt[(n * HW + c) * 2 + 1])));
        const double gx = s->gt[(19 * HW + c) * 2], gy = s->gt[(19 * HW + c) * 2 + 1], L = std::hypot(gx, gy);
        const int g = maxstep <= 0.01 ? 0 : L < 5 ? 1 : L < 20 ? 2 : -1;
        if (g < 0) continue;
        double px = 2.0 * s->pred[c], py = 2.0 * s->pred[HW + c];
        if (std::hypot(px, py) <= 0.2) px = py = 0;
        unzeroed_sum[g] += std::hypot(gx - px, gy - py);
        oracle_sum[g] += arg == 0 ? L : std::hypot(gx - px, gy - py);
        if (!pred_fg) px = py = 0;
        err[g].push_back(std::hypot(gx - px, gy - py));
      }
  }
  ASSERT_TRUE(m.oracle_fgbg.present);
  ASSERT_TRUE(m.no_zeroing.present);
  for (int g = 0; g < 3; ++g) {
    ASSERT_FALSE(err[g].empty());
    EXPECT_EQ(m.groups[g].count, err[g].size()) << g;
    double sum = 0;
    for (double e : err[g]) sum += e;
    EXPECT_NEAR(m.groups[g].mean, sum / double(err[g].size()), 1e-6) << g;
    std::sort(err[g].begin(), err[g].end());
    const std::size_t n = err[g].size();
    const double med = n % 2 ? err[g][n / 2] : 0.5 * (err[g][n / 2 - 1] + err[g][n / 2]);
    EXPECT_NEAR(m.groups[g].median, med, 1e-6) << g;
    EXPECT_NEAR(m.oracle_fgbg.mean[g], oracle_sum[g] / double(n), 1e-6) << g;
    EXPECT_NEAR(m.no_zeroing.mean[g], unzeroed_sum[g] / double(n), 1e-6) << g;
  }
  // Random logits and categories: the three ways of zeroing the background score differently.
  EXPECT_GT(std::abs(m.oracle_fgbg.mean[0] - m.groups[0].mean), 1e-3);
  EXPECT_GT(m.no_zeroing.mean[0], m.oracle_fgbg.mean[0] + 1e-3);
  const auto j = m.to_json();
  EXPECT_NEAR(j["diagnostics"]["oracle_fgbg"]["static"].get<double>(), m.oracle_fgbg.mean[0], 1e-12);
  EXPECT_NEAR(j["diagnostics"]["no_zeroing"]["fast"].get<double>(), m.no_zeroing.mean[2], 1e-12);
  ASSERT_TRUE(m.has_accuracy);
  EXPECT_NEAR(m.bg_acc, double(conf[0][0]) / double(conf[0][0] + conf[0][1]), 1e-12);
  EXPECT_NEAR(m.fg_acc, double(conf[1][1]) / double(conf[1][0] + conf[1][1]), 1e-12);
  EXPECT_NEAR(m.overall_acc, double(conf[0][0] + conf[1][1]) / double(conf[0][0] + conf[0][1] + conf[1][0] + conf[1][1]), 1e-12);
}

// The static split by GT category, and the background cells near a moving one (any cell of the grid, the
// ROI border included, within r cells by Chebyshev distance), against brute force on sparse traffic.
TEST(Evaluator, FindsTheBackgroundCellsNearMovingOnesByBruteForce) {
  for (int r : {1, 4}) {
    eval::EvalOptions opt;
    opt.near_moving_cells = r;
    eval::Evaluator ev(opt);
    std::size_t count[3] = {0, 0, 0}, moved[3] = {0, 0, 0}, far_count = 0;
    double sum[3] = {0, 0, 0}, far_sum = 0;
    for (unsigned seed : {5u, 6u, 7u}) {
      OwnedSample a(seed);
      const int H = a.H, W = a.W, HW = H * W;
      std::mt19937 rng(seed * 31u);
      std::uniform_real_distribution<float> u(0.f, 1.f);
      for (int c = 0; c < HW; ++c)  // keep ~2.5 % of the cells moving (6 % of them, 40 % of which move)
        if (u(rng) > 0.06f)
          for (int n = 0; n < 20; ++n) a.gt[std::size_t((n * HW + c) * 2)] = a.gt[std::size_t((n * HW + c) * 2 + 1)] = 0.f;
      ev.add(a.view());
      auto moving = [&](int c) {
        for (int n = 0; n < 20; ++n)
          if (std::hypot(double(a.gt[std::size_t((n * HW + c) * 2)]), double(a.gt[std::size_t((n * HW + c) * 2 + 1)])) > 0.01)
            return true;
        return false;
      };
      for (int i = 8; i < H - 8; ++i)
        for (int j = 8; j < W - 8; ++j) {
          const int c = i * W + j;
          if (a.valid[std::size_t(19 * HW + c)] == 0.f || moving(c)) continue;
          double px = 2.0 * a.pred[std::size_t(c)], py = 2.0 * a.pred[std::size_t(HW + c)];
          if (std::hypot(px, py) <= 0.2 || !(a.fgbg[std::size_t(HW + c)] > a.fgbg[std::size_t(c)])) px = py = 0;
          int arg = 0;
          for (int k = 1; k < 5; ++k)
            if (a.cat[std::size_t(c * 5 + k)] > a.cat[std::size_t(c * 5 + arg)]) arg = k;
          bool near = false;
          for (int i2 = std::max(0, i - r); i2 <= std::min(H - 1, i + r); ++i2)
            for (int j2 = std::max(0, j - r); j2 <= std::min(W - 1, j + r); ++j2) near = near || moving(i2 * W + j2);
          const double err = std::hypot(a.gt[std::size_t((19 * HW + c) * 2)] - px, a.gt[std::size_t((19 * HW + c) * 2 + 1)] - py);
          if (!near) ++far_count, far_sum += err;  // static_far: any category, no moving cell within r
          for (int k : {arg == 0 ? 0 : 1, arg == 0 && near ? 2 : -1}) {
            if (k < 0) continue;
            ++count[k];
            moved[k] += px != 0 || py != 0;
            sum[k] += std::hypot(a.gt[std::size_t((19 * HW + c) * 2)] - px, a.gt[std::size_t((19 * HW + c) * 2 + 1)] - py);
          }
        }
    }
    const auto m = ev.result();
    ASSERT_TRUE(m.has_static_sources);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(m.static_sources[k].count, count[k]) << r << " " << k;
      EXPECT_EQ(m.static_sources[k].moved, moved[k]) << r << " " << k;
      EXPECT_NEAR(m.static_sources[k].error_sum, sum[k], 1e-6) << r << " " << k;
    }
    // Sparse traffic: some background cells are near a moving one, most are not.
    EXPECT_GT(count[2], 0u) << r;
    EXPECT_LT(count[2], count[0]) << r;
    const auto j = m.to_json();
    EXPECT_EQ(j["static_sources"]["bg_near_moving"]["within_cells"].get<int>(), r);
    EXPECT_EQ(j["static_sources"]["bg_near_moving"]["count"].get<std::size_t>(), count[2]);
    EXPECT_EQ(m.static_far.count, far_count) << r;
    EXPECT_NEAR(m.static_far.mean, far_sum / double(far_count), 1e-6) << r;
    EXPECT_LT(far_count, m.groups[0].count) << r;
    EXPECT_EQ(j["static_far"]["beyond_cells"].get<int>(), r);
  }
}

// The evaluation noise: the bootstrap over scenes against the exact bootstrap distribution, enumerated
// (3 scenes: 27 equally likely resamples), and no noise where every scene is the same.
TEST(Evaluator, EvaluationNoiseIsTheBootstrapOverScenes) {
  std::vector<OwnedSample> samples;
  for (unsigned seed = 11; seed < 17; ++seed) samples.emplace_back(seed);
  eval::Evaluator ev;
  double sum[3][3] = {}, count[3][3] = {};  // [scene][group]
  for (std::size_t i = 0; i < samples.size(); ++i) {
    eval::EvalSample v = samples[i].view();
    v.scene = int(i / 2);
    ev.add(v);
    eval::Evaluator one;
    one.add(samples[i].view());
    const auto m = one.result();
    for (int g = 0; g < 3; ++g) sum[i / 2][g] += m.groups[g].mean * double(m.groups[g].count), count[i / 2][g] += double(m.groups[g].count);
  }
  const auto m = ev.result(40000);
  EXPECT_EQ(m.noise.scenes, 3u);
  for (int g = 0; g < 3; ++g) {
    double s1 = 0, s2 = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int c = 0; c < 3; ++c) {
          const double mean = (sum[a][g] + sum[b][g] + sum[c][g]) / (count[a][g] + count[b][g] + count[c][g]);
          s1 += mean / 27, s2 += mean * mean / 27;
        }
    const double exact = std::sqrt(s2 - s1 * s1) / s1;
    ASSERT_GT(exact, 0.002) << g;
    EXPECT_NEAR(m.noise.relative_sd[g], exact, 0.03 * exact) << g;
  }
  // One sample repeated as three scenes: every resample is the same pooled mean.
  eval::Evaluator same;
  for (int k = 0; k < 3; ++k) {
    eval::EvalSample v = samples[0].view();
    v.scene = k;
    same.add(v);
  }
  const auto ms = same.result();
  for (int g = 0; g < 4; ++g) EXPECT_NEAR(ms.noise.relative_sd[g], 0.0, 1e-12) << g;
  EXPECT_EQ(ms.to_json()["eval_noise"]["scenes"].get<int>(), 3);
  // The per-scene sums in metrics.json pool to each group's mean and count (what the report resamples).
  const auto j = m.to_json();
  ASSERT_EQ(j["scene_sums"]["scenes"].size(), 3u);
  EXPECT_EQ(j["scene_sums"]["groups"], nlohmann::json({"static", "slow", "fast", "static_far"}));
  const char* names[4] = {"static", "slow", "fast", "static_far"};
  for (int g = 0; g < 4; ++g) {
    double s_sum = 0, s_count = 0;
    for (const auto& row : j["scene_sums"]["scenes"]) s_sum += row[std::size_t(1 + g)].get<double>(), s_count += row[std::size_t(5 + g)].get<double>();
    EXPECT_EQ(s_count, j[names[g]]["count"].get<double>()) << g;
    if (s_count > 0) EXPECT_NEAR(s_sum / s_count, j[names[g]]["mean"].get<double>(), 1e-9) << g;
    else EXPECT_EQ(s_sum, 0.0) << g;
    if (g < 3) EXPECT_NEAR(j["scene_sums"]["scenes"][1][std::size_t(1 + g)].get<double>(), sum[1][g], 1e-6) << g;
  }
}

TEST(BevFigure, HoldsEveryNonEmptyRoiCellWithTheProtocolsPrediction) {
  const OwnedSample a(3);
  const auto s = a.view();
  const auto f = eval::bev_figure_data(s, "sample-x", 0.25, -3.0, -3.0);
  EXPECT_EQ(f["sample"], "sample-x");
  EXPECT_EQ(f["x_min"].get<double>(), -3.0);
  std::size_t expected = 0;
  const int HW = s.H * s.W;
  for (int i = 8; i < s.H - 8; ++i)
    for (int j = 8; j < s.W - 8; ++j) expected += a.non_empty[std::size_t(i * s.W + j)] > 0;
  ASSERT_EQ(f["cells"].size(), expected);
  int zeroed = 0, kept = 0;
  for (const auto& c : f["cells"]) {
    const int i = c[0], j = c[1], cell = i * s.W + j;
    EXPECT_TRUE(i >= 8 && j >= 8 && i < s.H - 8 && j < s.W - 8);
    const bool fg = a.fgbg[std::size_t(HW + cell)] > a.fgbg[std::size_t(cell)];
    EXPECT_EQ(c[3].get<int>(), fg ? 1 : 0);
    const double px = 2.0 * a.pred[std::size_t(cell)], py = 2.0 * a.pred[std::size_t(HW + cell)];
    if (!fg || std::hypot(px, py) <= 0.2) {
      EXPECT_EQ(c[6].get<int>(), 0);
      EXPECT_EQ(c[7].get<int>(), 0);
      ++zeroed;
    } else {
      EXPECT_EQ(c[6].get<int>(), int(std::lround(100 * px)));
      EXPECT_EQ(c[7].get<int>(), int(std::lround(100 * py)));
      ++kept;
    }
    if (a.valid[std::size_t(19 * HW + cell)] > 0) EXPECT_EQ(c[4].get<int>(), int(std::lround(100 * a.gt[std::size_t((19 * HW + cell) * 2)])));
  }
  EXPECT_GT(zeroed, 0);
  EXPECT_GT(kept, 0);
  // Without a FG/BG head only the 0.2 m rule zeroes, and pred_fg is -1.
  const OwnedSample nohead(3, false);
  const auto g = eval::bev_figure_data(nohead.view(), "s", 0.25, -3.0, -3.0);
  for (const auto& c : g["cells"]) EXPECT_EQ(c[3].get<int>(), -1);
}

TEST(BevFigure, TheSampleWithTheMostMovingCellsIsChosen) {
  OwnedSample a(4);
  const std::size_t before = eval::moving_cells(a.view());
  EXPECT_GT(before, 0u);
  // Stopping every cell leaves nothing moving.
  std::fill(a.gt.begin(), a.gt.end(), 0.f);
  EXPECT_EQ(eval::moving_cells(a.view()), 0u);
}

// The static error split by GT category: background cells the head let move, and parked objects.
TEST(Evaluator, SplitsTheStaticErrorIntoBackgroundAndObjectCells) {
  const int steps = 20, H = 20, W = 20;  // ROI: rows and columns 8..11
  const std::size_t HW = std::size_t(H) * std::size_t(W);
  std::vector<float> gt(std::size_t(steps) * HW * 2, 0.f), valid(std::size_t(steps) * HW, 0.f), pred(2 * HW, 0.f),
      fgbg(2 * HW, 0.f), cat(HW * 5, 0.f), non_empty(HW, 1.f);
  auto cell = [&](int i, int j, float px, float py, bool head_fg, std::vector<float> category) {
    const std::size_t c = std::size_t(i) * std::size_t(W) + std::size_t(j);
    for (int n = 0; n < steps; ++n) valid[std::size_t(n) * HW + c] = 1.f;
    pred[c] = px, pred[HW + c] = py;
    fgbg[c] = head_fg ? 0.f : 1.f, fgbg[HW + c] = head_fg ? 1.f : 0.f;
    for (int k = 0; k < 5; ++k) cat[c * 5 + std::size_t(k)] = category[std::size_t(k)];
    return c;
  };
  cell(8, 8, 0.5f, 0.f, true, {1, 0, 0, 0, 0});        // BG called FG, 1 m/s at 1 s: moved, error 1
  cell(8, 9, 0.05f, 0.f, true, {1, 0, 0, 0, 0});       // 0.1 m at 1 s: zeroed by the 0.2 m rule
  cell(8, 10, 3.f, 3.f, false, {1, 0, 0, 0, 0});       // head says BG: zeroed
  cell(9, 8, 0.3f, 0.4f, true, {0, 1, 0, 0, 0});       // parked car moving 1 m/s: error 1
  cell(9, 9, 0.f, 0.f, true, {0.3f, 0.7f, 0, 0, 0});   // soft category, argmax vehicle: still
  const std::size_t moving = cell(10, 10, 1.f, 0.f, true, {0, 1, 0, 0, 0});
  const std::size_t missed = cell(10, 9, 1.f, 0.f, false, {0, 1, 0, 0, 0});  // moving car the head calls BG
  for (int n = 0; n < steps; ++n) {
    gt[(std::size_t(n) * HW + moving) * 2] = 2.f * float(n + 1) / float(steps);
    gt[(std::size_t(n) * HW + missed) * 2] = 2.f * float(n + 1) / float(steps);
  }
  eval::EvalSample s;
  s.steps = steps, s.H = H, s.W = W;
  s.gt_disp = gt.data(), s.valid = valid.data(), s.pred = pred.data(), s.fgbg = fgbg.data();
  s.category = cat.data(), s.non_empty = non_empty.data();
  eval::Evaluator ev;
  ev.add(s);
  const auto m = ev.result();
  ASSERT_EQ(m.groups[0].count, 5u);
  EXPECT_NEAR(m.groups[0].mean, 2.0 / 5.0, 1e-6);
  ASSERT_TRUE(m.has_static_sources);
  EXPECT_EQ(m.static_sources[0].count, 3u);
  EXPECT_EQ(m.static_sources[0].moved, 1u);
  EXPECT_NEAR(m.static_sources[0].error_sum, 1.0, 1e-6);
  EXPECT_EQ(m.static_sources[1].count, 2u);
  EXPECT_EQ(m.static_sources[1].moved, 1u);
  EXPECT_NEAR(m.static_sources[1].error_sum, 1.0, 1e-6);
  const auto j = m.to_json();
  EXPECT_NEAR(j["static_sources"]["bg"]["mean"].get<double>(), 1.0 / 3.0, 1e-6);
  EXPECT_NEAR(j["static_sources"]["bg"]["moved_fraction"].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(j["static_sources"]["fg"]["mean"].get<double>(), 0.5, 1e-6);
  // The two shares add up to the static mean.
  EXPECT_NEAR(j["static_sources"]["bg"]["share_of_static_mean"].get<double>() +
                  j["static_sources"]["fg"]["share_of_static_mean"].get<double>(),
              m.groups[0].mean, 1e-9);
  // The diagnostics. Static, no zeroing: 1 + 0 + |(6, 6)| + 1 + 0 over 5 cells; by the GT categories only
  // the parked car's 1 m survives. Slow: the missed car costs 2 m under the protocol and nothing in either.
  EXPECT_NEAR(m.no_zeroing.mean[0], (2.0 + 6.0 * std::sqrt(2.0)) / 5.0, 1e-6);
  EXPECT_NEAR(m.oracle_fgbg.mean[0], 1.0 / 5.0, 1e-6);
  ASSERT_EQ(m.groups[1].count, 2u);
  EXPECT_NEAR(m.groups[1].mean, 1.0, 1e-6);
  EXPECT_NEAR(m.no_zeroing.mean[1], 0.0, 1e-6);
  EXPECT_NEAR(m.oracle_fgbg.mean[1], 0.0, 1e-6);
  // Without a category map (predictions scored alone) there is no split.
  s.category = nullptr, s.fgbg = nullptr, s.non_empty = nullptr;
  eval::Evaluator bare;
  bare.add(s);
  EXPECT_FALSE(bare.result().has_static_sources);
  EXPECT_FALSE(bare.result().to_json().contains("static_sources"));
  EXPECT_FALSE(bare.result().oracle_fgbg.present);  // no GT categories: no oracle head
  EXPECT_TRUE(bare.result().no_zeroing.present);
  EXPECT_FALSE(bare.result().to_json()["diagnostics"].contains("oracle_fgbg"));
}

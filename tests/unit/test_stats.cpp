// Welch's t-test behind the reports' "n.s." marks: the incomplete beta function and the Student t tail
// against closed forms, t tables and a brute-force integral of the t density.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "report/scene_noise.hpp"
#include "report/stats.hpp"

using namespace motionlab::report;

namespace {

// P(|T| >= t) by Simpson's rule on the density over [0, t], for an oracle independent of the beta function.
double t_tail_by_integration(double t, double df) {
  const double c = std::exp(std::lgamma(0.5 * (df + 1)) - std::lgamma(0.5 * df)) / std::sqrt(df * M_PI);
  auto pdf = [&](double x) { return c * std::pow(1 + x * x / df, -0.5 * (df + 1)); };
  const int n = 200000;
  const double h = t / n;
  double s = pdf(0) + pdf(t);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * pdf(i * h);
  return 1.0 - 2.0 * s * h / 3.0;
}

}  // namespace

TEST(Stats, IncompleteBetaMatchesClosedForms) {
  for (double x : {0.0, 0.01, 0.3, 0.5, 0.77, 0.999, 1.0}) {
    EXPECT_NEAR(incomplete_beta(1, 1, x), x, 1e-12);
    EXPECT_NEAR(incomplete_beta(3.5, 1, x), std::pow(x, 3.5), 1e-12);
    EXPECT_NEAR(incomplete_beta(1, 2.25, x), 1 - std::pow(1 - x, 2.25), 1e-12);
    EXPECT_NEAR(incomplete_beta(2.5, 0.5, x), 1 - incomplete_beta(0.5, 2.5, 1 - x), 1e-12);
  }
  EXPECT_THROW(incomplete_beta(0, 1, 0.5), std::invalid_argument);
  EXPECT_THROW(incomplete_beta(1, 1, 1.5), std::invalid_argument);
}

TEST(Stats, StudentTailMatchesTablesAndIntegration) {
  // Two-sided 5 % critical values of the t table.
  EXPECT_NEAR(student_t_two_sided_p(12.7062, 1), 0.05, 1e-5);
  EXPECT_NEAR(student_t_two_sided_p(4.3027, 2), 0.05, 1e-5);
  EXPECT_NEAR(student_t_two_sided_p(2.7764, 4), 0.05, 1e-5);
  EXPECT_NEAR(student_t_two_sided_p(1.95996, 1e7), 0.05, 1e-5);
  EXPECT_NEAR(student_t_two_sided_p(0, 3), 1.0, 1e-12);
  EXPECT_NEAR(student_t_two_sided_p(-2.7764, 4), student_t_two_sided_p(2.7764, 4), 1e-15);
  for (double df : {1.0, 2.6, 4.0, 9.3, 30.0})
    for (double t : {0.3, 1.0, 2.2, 5.0}) EXPECT_NEAR(student_t_two_sided_p(t, df), t_tail_by_integration(t, df), 1e-8) << t << " " << df;
}

TEST(Stats, WelchTest) {
  // Equal sizes and stds: t = (1 - 2) / sqrt(1/3 + 1/3), df = 4.
  const auto w = welch_t_test(1, 1, 3, 2, 1, 3);
  EXPECT_NEAR(w.t, -1 / std::sqrt(2.0 / 3), 1e-12);
  EXPECT_NEAR(w.df, 4, 1e-12);
  EXPECT_NEAR(w.p, t_tail_by_integration(1 / std::sqrt(2.0 / 3), 4), 1e-8);
  // Unequal variances: the Welch-Satterthwaite df.
  const auto u = welch_t_test(10, 2, 5, 7, 0.5, 3);
  const double v1 = 4.0 / 5, v2 = 0.25 / 3;
  EXPECT_NEAR(u.t, 3 / std::sqrt(v1 + v2), 1e-12);
  EXPECT_NEAR(u.df, (v1 + v2) * (v1 + v2) / (v1 * v1 / 4 + v2 * v2 / 2), 1e-12);
  // A large, consistent effect is significant; seed noise of the size of the effect is not.
  EXPECT_LT(welch_t_test(1.0, 0.05, 3, 2.0, 0.05, 3).p, 0.001);
  EXPECT_GT(welch_t_test(1.0, 0.3, 3, 1.2, 0.3, 3).p, 0.05);
  EXPECT_EQ(welch_t_test(1, 0, 2, 1, 0, 2).p, 1.0);
  EXPECT_EQ(welch_t_test(1, 0, 2, 2, 0, 2).p, 0.0);
  EXPECT_THROW(welch_t_test(1, 1, 1, 2, 1, 3), std::invalid_argument);
}

// The evaluation noise of a claim's change (report/scene_noise.hpp) against the exact bootstrap
// distribution (3 scenes: 27 equally likely resamples, the same for every run), on the log scale and on
// the value; a to-row that is the from-row scaled has no scene noise at all (the scenes' difficulty is
// common to both rows) though each run's own mean moves with the draw; runs of different scenes: none.
TEST(SceneNoise, TheChangeOverDrawsOfTheScenesSharedByBothRows) {
  using motionlab::store::SceneSumRow;
  const auto run = [](std::vector<std::pair<double, double>> sc) {  // (sum, count) of the slow group per scene
    std::vector<SceneSumRow> r;
    for (std::size_t i = 0; i < sc.size(); ++i) {
      SceneSumRow x;
      x.scene = static_cast<long long>(10 + i);
      x.sum[1] = sc[i].first, x.count[1] = sc[i].second;
      r.push_back(x);
    }
    return r;
  };
  const std::vector<std::vector<SceneSumRow>> from{run({{3, 2}, {10, 4}, {1, 3}}), run({{4, 2}, {7, 4}, {2, 3}})};
  const std::vector<std::vector<SceneSumRow>> to{run({{2, 2}, {9, 4}, {0.5, 3}}), run({{1, 2}, {8, 4}, {1.5, 3}}),
                                                 run({{2.5, 2}, {4, 4}, {1, 3}})};
  for (bool log_scale : {true, false}) {
    const auto f = [&](double x) { return log_scale ? std::log(std::max(x, 1e-3)) : x; };
    double s1 = 0, s2 = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        for (int c = 0; c < 3; ++c) {
          const auto row = [&](const std::vector<std::vector<SceneSumRow>>& runs) {
            double acc = 0;
            for (const auto& r : runs)
              acc += f((r[a].sum[1] + r[b].sum[1] + r[c].sum[1]) / (r[a].count[1] + r[b].count[1] + r[c].count[1]));
            return acc / double(runs.size());
          };
          const double change = row(to) - row(from);
          s1 += change / 27, s2 += change * change / 27;
        }
    const double exact = std::sqrt(s2 - s1 * s1);
    ASSERT_GT(exact, 0.01);
    const auto n = motionlab::report::scene_noise_of_change(from, to, 1, log_scale, 40000);
    ASSERT_TRUE(n.present);
    EXPECT_EQ(n.scenes, 3u);
    EXPECT_NEAR(n.sd, exact, 0.03 * exact) << log_scale;
  }
  // to = from x 0.7 in every scene: log change log 0.7 on every draw.
  std::vector<std::vector<SceneSumRow>> scaled = from;
  for (auto& r : scaled)
    for (auto& x : r) x.sum[1] *= 0.7;
  const auto z = motionlab::report::scene_noise_of_change(from, scaled, 1, true);
  ASSERT_TRUE(z.present);
  EXPECT_LT(z.sd, 1e-12);
  EXPECT_GT(motionlab::report::scene_noise_of_change(from, to, 1, true).sd, 0.01);
  // Another set of scenes in one run, a group without cells, fewer than two scenes: no noise to report.
  auto other = to;
  other[1][2].scene = 99;
  EXPECT_FALSE(motionlab::report::scene_noise_of_change(from, other, 1, true).present);
  EXPECT_FALSE(motionlab::report::scene_noise_of_change(from, to, 2, true).present);
  EXPECT_FALSE(motionlab::report::scene_noise_of_change({run({{1, 1}})}, {run({{2, 1}})}, 1, true).present);
  EXPECT_EQ(motionlab::report::scene_group_of("fast.mean"), 2);
  EXPECT_EQ(motionlab::report::scene_group_of("bg_acc"), -1);
}

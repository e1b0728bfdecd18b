// Welch's t-test behind the reports' "n.s." marks: the incomplete beta function and the Student t tail
// against closed forms, t tables and a brute-force integral of the t density.
#include <gtest/gtest.h>

#include <cmath>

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

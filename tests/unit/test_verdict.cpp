// The statistics behind the claims' verdicts (docs/statistics.md), against hand computations (the
// reference numbers from scipy.stats 1.10: ttest_rel, ttest_ind(equal_var=False), t.ppf, fisher_exact),
// and the sequential rule of `sweep run --until-decided` against a null simulation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "report/stats.hpp"
#include "report/verdict.hpp"

using namespace motionlab::report;

namespace {

std::vector<RunValue> runs(std::vector<double> values, std::int64_t first_seed = 0) {
  std::vector<RunValue> out;
  for (double v : values) out.push_back({first_seed++, v, false, "v1", 1, ""});
  return out;
}

ClaimData claim(std::vector<RunValue> from, std::vector<RunValue> to, int expect = -1) {
  ClaimData c;
  c.from = std::move(from), c.to = std::move(to), c.expect = expect;
  return c;
}

}  // namespace

TEST(Verdict, QuantilesInvertTheDistributions) {
  EXPECT_NEAR(student_t_quantile(0.975, 2), 4.302652729911275, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.95, 7.5), 1.8757474791963804, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.01, 3.3), -4.226609156701624, 1e-9);
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-9);
  EXPECT_NEAR(normal_cdf(-1.3), 0.09680048458561036, 1e-12);
  for (double q : {0.001, 0.2, 0.5, 0.8, 0.999}) EXPECT_NEAR(student_t_cdf(student_t_quantile(q, 4.2), 4.2), q, 1e-10);
}

TEST(Verdict, PairedAndWelchDifferencesWithIntervals) {
  const std::vector<double> a{std::log(0.50), std::log(0.60), std::log(0.55)}, b{std::log(0.40), std::log(0.42), std::log(0.47)};
  const Difference p = mean_difference(a, b, true);
  EXPECT_NEAR(p.estimate, -0.2456680262584515, 1e-12);
  EXPECT_NEAR(p.se, 0.0586785457910681, 1e-12);
  EXPECT_NEAR(p.t, -4.186675435570295, 1e-9);
  EXPECT_NEAR(p.p, 0.05259075619253978, 1e-9);
  EXPECT_NEAR(p.lo95, -0.49814143149361434, 1e-9);
  EXPECT_NEAR(p.hi95, 0.006805378976711379, 1e-9);
  const Difference w = mean_difference(a, b, false);
  EXPECT_NEAR(w.t, -3.456356350851908, 1e-9);
  EXPECT_NEAR(w.df, 3.962410710405476, 1e-9);
  EXPECT_NEAR(w.p, 0.026296942454365885, 1e-9);
  EXPECT_NEAR(w.lo95, -0.4437503929406402, 1e-9);
  EXPECT_NEAR(w.hi95, -0.04758565957626279, 1e-9);
  EXPECT_LT(w.lo95, w.lo90);
  EXPECT_GT(w.hi95, w.hi90);
  EXPECT_THROW(mean_difference({1}, {1, 2}, false), std::invalid_argument);
  EXPECT_THROW(mean_difference({1, 2}, {1, 2, 3}, true), std::invalid_argument);
}

TEST(Verdict, WorkedClaimPairedWhereTheSeedsMatchWelchWhereTheyDoNot) {
  // Row (a) -> row (b), static error, seeds 0-2 in both: paired on the logarithms.
  Inference x = infer(claim(runs({0.50, 0.60, 0.55}), runs({0.40, 0.42, 0.47})));
  EXPECT_TRUE(x.diff.paired);
  EXPECT_NEAR(x.effect, 0.7821818456633353, 1e-12);  // the ratio of geometric means
  EXPECT_NEAR(x.effect_lo, std::exp(-0.49814143149361434), 1e-9);
  EXPECT_NEAR(x.effect_hi, std::exp(0.006805378976711379), 1e-9);
  EXPECT_NEAR(x.p, 0.05259075619253978, 1e-9);
  // The second row on seeds 3-5: Welch.
  Inference y = infer(claim(runs({0.50, 0.60, 0.55}), runs({0.40, 0.42, 0.47}, 3)));
  EXPECT_FALSE(y.diff.paired);
  EXPECT_NEAR(y.p, 0.026296942454365885, 1e-9);
  // Two code versions: Welch, and the claim is mixed.
  auto mixed_to = runs({0.40, 0.42, 0.47});
  mixed_to[1].version = "v2";
  Inference z = infer(claim(runs({0.50, 0.60, 0.55}), mixed_to));
  EXPECT_FALSE(z.diff.paired);
  ASSERT_EQ(z.mixed.size(), 1u);
  EXPECT_EQ(z.mixed[0], "code versions");
  // Verdicts over the three as one family: q = BH of (0.0526, 0.0263, 0.0263) = (0.0526, 0.0394, 0.0394).
  std::vector<Inference*> fam{&x, &y, &z};
  decide(fam, false);
  EXPECT_NEAR(x.q, 0.05259075619253978, 1e-9);
  EXPECT_NEAR(y.q, 0.026296942454365885 * 1.5, 1e-9);
  EXPECT_EQ(x.verdict, "undecided");
  EXPECT_EQ(y.verdict, "reproduced");
  EXPECT_EQ(z.verdict, "undecided (mixed runs)");
  EXPECT_EQ(z.verdict_if_allowed, "reproduced");
  decide(fam, true);
  EXPECT_EQ(z.verdict, "reproduced");
  // The paper's direction the other way: reversed.
  Inference r = infer(claim(runs({0.50, 0.60, 0.55}), runs({0.40, 0.42, 0.47}, 3), +1));
  std::vector<Inference*> one{&r};
  decide(one, false);
  EXPECT_EQ(r.verdict, "reversed");
}

TEST(Verdict, CollapsedRunsAreCountedTestedByFisherAndLeftOutOfTheErrorTest) {
  auto to = runs({0.40, 0.42, 0.47, 1e-7});
  to[3].collapsed = true;  // seed 3 predicts no motion: static error 1e-7 m
  Inference x = infer(claim(runs({0.50, 0.60, 0.55}), to));
  EXPECT_EQ(x.n_to, 4);
  EXPECT_EQ(x.collapsed_to, 1);
  EXPECT_EQ(x.used_to, 3);
  EXPECT_NEAR(x.collapse_p, 1.0, 1e-12);
  EXPECT_TRUE(x.diff.paired);  // the runs that moved: seeds 0-2 in both rows
  EXPECT_NEAR(x.p, 0.05259075619253978, 1e-9);
  // Fisher's exact test, two-sided.
  EXPECT_NEAR(fisher_exact_p(4, 6, 0, 6), 0.060606060606060615, 1e-12);
  EXPECT_NEAR(fisher_exact_p(1, 3, 3, 3), 0.4, 1e-12);
  EXPECT_NEAR(fisher_exact_p(2, 3, 2, 3), 1.0, 1e-12);
  // Static errors below the floor count as 1 mm: two such rows do not differ.
  Inference f = infer(claim(runs({1e-6, 3e-5}), runs({2e-7, 4e-4})));
  EXPECT_EQ(f.diff.estimate, 0);
  EXPECT_EQ(f.p, 1);
  // An accuracy claim keeps every run and is tested on the values.
  ClaimData acc = claim(runs({0.90, 0.91, 0.92}), runs({0.95, 0.96, 0.94}), +1);
  acc.error_metric = false;
  acc.to[0].collapsed = true;
  Inference g = infer(acc);
  EXPECT_EQ(g.used_to, 3);
  EXPECT_NEAR(g.effect, 0.04, 1e-12);
  // One moved run of two in a row: undecided (collapsed); one run done: pending.
  auto one = runs({0.40, 1e-7});
  one[1].collapsed = true;
  Inference h = infer(claim(runs({0.5, 0.6}), one));
  EXPECT_FALSE(h.testable);
  Inference k = infer(claim(runs({0.5, 0.6}), runs({0.4})));
  std::vector<Inference*> fam{&h, &k};
  decide(fam, false);
  EXPECT_EQ(h.verdict, "undecided (collapsed)");
  EXPECT_EQ(k.verdict, "pending");
}

TEST(Verdict, EquivalenceByTwoOneSidedTests) {
  // Logs of the values, Welch (different seeds), margin +-10 % (log 1.1): p = max of the one-sided p's.
  Inference x = infer(claim(runs({1.00, 1.02, 0.98, 1.01}), runs({1.01, 0.99, 1.00, 1.02}, 10)));
  EXPECT_NEAR(x.diff.estimate, 0.002538092866004504, 1e-12);
  EXPECT_NEAR(x.diff.se, 0.01069117526862088, 1e-12);
  EXPECT_NEAR(x.diff.df, 5.56939903493088, 1e-9);
  EXPECT_NEAR(x.tost, 9.643049494493498e-05, 1e-9);
  std::vector<Inference*> fam{&x};
  decide(fam, false);
  EXPECT_EQ(x.verdict, "equivalent");
  // The same rows with a 0.1 % margin: undecided, with the effect this design detects and the seeds it needs.
  ClaimData narrow = claim(runs({1.00, 1.02, 0.98, 1.01}), runs({1.01, 0.99, 1.00, 1.02}, 10));
  narrow.margin = 0.001;
  Inference y = infer(narrow);
  std::vector<Inference*> fam2{&y};
  decide(fam2, false);
  EXPECT_EQ(y.verdict, "undecided");
  EXPECT_GT(y.mde, 0.01);
  EXPECT_GT(y.seeds_needed, 4);
  // The interval check and the p agree: p < 0.05 exactly when the 90 % interval lies inside the margin.
  const Difference d = mean_difference({0.0, 0.1, 0.2, 0.05}, {0.1, 0.15, 0.3, 0.1}, false);
  for (double m : {0.05, 0.1, 0.2, 0.3, 0.5}) EXPECT_EQ(tost_p(d, m) < 0.05, d.lo90 > -m && d.hi90 < m) << m;
}

TEST(Verdict, BenjaminiHochbergWithTies) {
  // Sorted: 0.001 0.01 0.03 0.04 0.04 0.5; m p / i = 0.006 0.03 0.06 0.06 0.048 0.5; step-up minima.
  const auto q = bh_qvalues({0.01, 0.04, 0.03, 0.04, 0.5, 0.001});
  const std::vector<double> want{0.03, 0.048, 0.048, 0.048, 0.5, 0.006};
  ASSERT_EQ(q.size(), want.size());
  for (std::size_t i = 0; i < q.size(); ++i) EXPECT_NEAR(q[i], want[i], 1e-12) << i;
  EXPECT_TRUE(bh_qvalues({}).empty());
  EXPECT_NEAR(bh_qvalues({0.2})[0], 0.2, 1e-15);
}

TEST(Verdict, PowerAndTheSeedsItNeeds) {
  // (t_{0.975,10} + t_{0.8,10}) * 0.15 * sqrt(2/6).
  EXPECT_NEAR(minimum_detectable_effect(0.15, 6, 6), 0.2690911259881123, 1e-9);
  EXPECT_NEAR(t_test_power(0.2, 0.15, 6, 6), 0.5321209742001813, 1e-9);
  const int n = seeds_for_power(0.2, 0.15);
  EXPECT_LE(minimum_detectable_effect(0.15, n, n), 0.2);
  EXPECT_GT(minimum_detectable_effect(0.15, n - 1, n - 1), 0.2);
  EXPECT_GE(t_test_power(0.2, 0.15, n, n), 0.8);
  EXPECT_EQ(seeds_for_power(0, 0.15), 1001);
  // Paired: (t_{0.975,4} + t_{0.8,4}) * 0.1 / sqrt(5).
  EXPECT_NEAR(paired_minimum_detectable_effect(0.1, 5), 0.16624761500103716, 1e-9);
  const int m = paired_seeds_for_power(0.1, 0.1);
  EXPECT_LE(paired_minimum_detectable_effect(0.1, m), 0.1);
  EXPECT_GT(paired_minimum_detectable_effect(0.1, m - 1), 0.1);
}

TEST(Verdict, OBrienFlemingSpendingPlan) {
  const SequentialPlan p = obrien_fleming_plan({3, 5, 8, 12});
  const std::vector<double> spent{8.857543832130332e-05, 0.002394507788339384, 0.016374666450048148, 0.05};
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(p.spent[k], spent[k], 1e-9) << k;
  EXPECT_NEAR(p.increment[3], 0.05 - 0.016374666450048148, 1e-9);
  EXPECT_THROW(obrien_fleming_plan({3, 3}), std::invalid_argument);
  EXPECT_EQ(default_stages(3, 12), (std::vector<int>{3, 5, 8, 12}));
  EXPECT_EQ(default_stages(4, 20), (std::vector<int>{4, 5, 8, 12, 18, 20}));
  EXPECT_EQ(default_stages(3, 3), (std::vector<int>{3}));
}

// `--until-decided` as the runner applies it: looks at 3, 5, 8 and 12 seeds, a claim stops when it is
// decided alone (its sequential p < 0.05: significant; or its sequential TOST p < 0.05: equivalent).
// Under the null (no difference) at most 5 % of 10,000 claims may end significant; power is reported
// for a planted 20 % effect at the seed spread of slow errors (log-sd 0.1).
TEST(Verdict, UntilDecidedKeepsTheFalsePositiveRateUnderTheNull) {
  const SequentialPlan plan = obrien_fleming_plan(default_stages(3, 12));
  const auto simulate = [&](double log_effect, std::uint32_t seed, int claims, double* mean_runs) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.1);
    int significant = 0;
    double total_runs = 0;
    for (int i = 0; i < claims; ++i) {
      std::vector<double> a, b;
      ClaimData c;
      c.expect = -1;
      c.power = false;
      for (std::size_t k = 0; k < plan.stages.size(); ++k) {
        while (int(a.size()) < plan.stages[k]) a.push_back(std::exp(noise(rng))), b.push_back(std::exp(log_effect + noise(rng)));
        c.from = runs(a), c.to = runs(b);
        const Inference x = infer(c, &plan);
        if (decided_alone(x) || k + 1 == plan.stages.size()) {
          significant += x.p < kAlpha;
          total_runs += 2.0 * double(a.size());
          break;
        }
      }
    }
    *mean_runs = total_runs / claims;
    return double(significant) / claims;
  };
  double runs_null = 0, runs_effect = 0;
  const double fpr = simulate(0.0, 20261220, 10000, &runs_null);
  const double power = simulate(std::log(0.8), 7, 2000, &runs_effect);
  std::printf("until-decided: false-positive rate %.4f under the null (%.1f runs per claim); power %.3f for a 20 %% effect (%.1f runs)\n",
              fpr, runs_null, power, runs_effect);
  EXPECT_LE(fpr, 0.05);
  EXPECT_GT(fpr, 0.01);     // not a test that never rejects
  EXPECT_GT(power, 0.9);
}

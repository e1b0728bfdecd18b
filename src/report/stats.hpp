// The statistics of the reports and of `sweep run --until-decided` (docs/statistics.md): Student t and
// normal distributions, Welch's and the paired t-test with confidence intervals, two one-sided tests
// (equivalence), Benjamini-Hochberg q-values, Fisher's exact test, the power of a two-sample t-test, and
// an O'Brien-Fleming-type alpha-spending plan for adding seeds in stages.
#pragma once

#include <cstdint>
#include <vector>

namespace motionlab::report {

// Regularised incomplete beta function I_x(a, b), a, b > 0, x in [0, 1].
double incomplete_beta(double a, double b, double x);

// P(|T| >= |t|) for Student's t with df > 0 degrees of freedom (df need not be an integer).
double student_t_two_sided_p(double t, double df);
// P(T <= t).
double student_t_cdf(double t, double df);
// The q-quantile of Student's t, q in (0, 1).
double student_t_quantile(double q, double df);

double normal_cdf(double z);
double normal_quantile(double q);  // q in (0, 1)

struct WelchTest {
  double t = 0, df = 0, p = 1;
};

// Two samples given as mean, sample std (n - 1 normaliser) and size; both n >= 2. Two zero stds: p = 0
// when the means differ, 1 when they are equal.
WelchTest welch_t_test(double mean1, double std1, int n1, double mean2, double std2, int n2);

// The difference mean(b) - mean(a) of two samples with its standard error, degrees of freedom, two-sided
// p, 95 % and 90 % confidence intervals: Welch's unequal-variance t (paired = false) or the paired t on
// b[i] - a[i] (paired = true: a and b of one size, element i of both from the same seed). Needs n >= 2
// in each sample. A zero standard error gives p 0 (a difference) or 1 (none) and intervals of width 0.
struct Difference {
  bool paired = false;
  int n_a = 0, n_b = 0;
  double estimate = 0, se = 0, df = 0, t = 0, p = 1;
  double lo95 = 0, hi95 = 0, lo90 = 0, hi90 = 0;
};
Difference mean_difference(const std::vector<double>& a, const std::vector<double>& b, bool paired);

// Two one-sided tests of |difference| < margin (margin > 0): the larger of the two one-sided p values.
// p < alpha exactly when the (1 - 2 alpha) interval lies inside (-margin, margin).
double tost_p(const Difference& d, double margin);

// Benjamini-Hochberg adjusted p values (q-values), in the order of `p`; tied p values get equal q.
std::vector<double> bh_qvalues(const std::vector<double>& p);

// Fisher's exact test of a 2x2 table, two-sided (the tables no more probable than the observed one):
// k1 of n1 against k2 of n2.
double fisher_exact_p(int k1, int n1, int k2, int n2);

// Power of a two-sided two-sample t-test at level alpha (normal-shift approximation with t quantiles at
// df = n_a + n_b - 2) for a true difference `effect` at a common spread `sd`.
double t_test_power(double effect, double sd, int n_a, int n_b, double alpha = 0.05);
// The smallest |difference| that test detects with the given power: (t_{1-alpha/2} + t_{power}) sd sqrt(1/n_a + 1/n_b).
double minimum_detectable_effect(double sd, int n_a, int n_b, double alpha = 0.05, double power = 0.8);
// Seeds per row for that power at |effect|; `cap` + 1 when even `cap` seeds fall short.
int seeds_for_power(double effect, double sd, double alpha = 0.05, double power = 0.8, int cap = 1000);
// The same for the paired t-test on n per-seed differences of spread sd_diff (df = n - 1).
double paired_minimum_detectable_effect(double sd_diff, int n, double alpha = 0.05, double power = 0.8);
int paired_seeds_for_power(double effect, double sd_diff, double alpha = 0.05, double power = 0.8, int cap = 1000);

// Group-sequential plan: seeds per row at each look (increasing), alpha spent by the O'Brien-Fleming-type
// function alpha(t) = 2 - 2 Phi(z_{1 - alpha/2} / sqrt(t)) at information t = n_k / n_K, and each look's
// own level (the increment). A look's p is judged against its increment; the sequential p of a claim,
// min over looks of p_k * alpha / increment_k (capped at 1), is a valid p value under the null by the
// union bound, whatever the stopping (docs/statistics.md).
struct SequentialPlan {
  std::vector<int> stages;
  double alpha = 0.05;
  std::vector<double> spent;      // alpha(t_k), cumulative
  std::vector<double> increment;  // spent[k] - spent[k - 1]
};
SequentialPlan obrien_fleming_plan(const std::vector<int>& stages, double alpha = 0.05);
// The stages of `sweep run --until-decided`: 3, 5, 8, 12, 18, 27, 41, ... (then x1.5) below max_seeds, which is
// always the last; only those above `first` (the spec's own seed count, the first look) follow it.
std::vector<int> default_stages(int first, int max_seeds);

}  // namespace motionlab::report

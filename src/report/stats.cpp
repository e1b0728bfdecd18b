#include "report/stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace motionlab::report {

namespace {

// Continued fraction of I_x(a, b) (modified Lentz), converging fast for x < (a + 1) / (a + b + 2).
double beta_continued_fraction(double a, double b, double x) {
  constexpr double tiny = 1e-300, eps = 1e-15;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::fabs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 1000; ++m) {
    const double m2 = 2.0 * m;
    double num = m * (b - m) * x / ((a - 1.0 + m2) * (a + m2));  // even step
    d = 1.0 + num * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1.0 + num / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    h *= d * c;
    num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + 1.0 + m2));  // odd step
    d = 1.0 + num * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1.0 + num / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::fabs(step - 1.0) < eps) break;
  }
  return h;
}

}  // namespace

double incomplete_beta(double a, double b, double x) {
  if (!(a > 0) || !(b > 0)) throw std::invalid_argument("incomplete_beta: a and b must be positive");
  if (!(x >= 0 && x <= 1)) throw std::invalid_argument("incomplete_beta: x must lie in [0, 1]");
  if (x == 0) return 0;
  if (x == 1) return 1;
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_continued_fraction(a, b, x) / a;
  return 1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b;
}

double student_t_two_sided_p(double t, double df) {
  if (!(df > 0)) throw std::invalid_argument("student_t_two_sided_p: df must be positive");
  if (std::isinf(t)) return 0;
  return incomplete_beta(0.5 * df, 0.5, df / (df + t * t));
}

WelchTest welch_t_test(double mean1, double std1, int n1, double mean2, double std2, int n2) {
  if (n1 < 2 || n2 < 2) throw std::invalid_argument("welch_t_test: both samples need at least 2 values");
  WelchTest w;
  const double v1 = std1 * std1 / n1, v2 = std2 * std2 / n2, v = v1 + v2;
  if (v <= 0) {
    w.t = mean1 == mean2 ? 0 : std::numeric_limits<double>::infinity();
    w.df = double(n1 + n2 - 2);
    w.p = mean1 == mean2 ? 1 : 0;
    return w;
  }
  w.t = (mean1 - mean2) / std::sqrt(v);
  const double den = (v1 > 0 ? v1 * v1 / (n1 - 1) : 0.0) + (v2 > 0 ? v2 * v2 / (n2 - 1) : 0.0);
  w.df = v * v / den;
  w.p = student_t_two_sided_p(w.t, w.df);
  return w;
}


double student_t_cdf(double t, double df) {
  const double p = student_t_two_sided_p(t, df) / 2;
  return t < 0 ? p : 1 - p;
}

double student_t_quantile(double q, double df) {
  if (!(q > 0 && q < 1)) throw std::invalid_argument("student_t_quantile: q must lie in (0, 1)");
  if (!(df > 0)) throw std::invalid_argument("student_t_quantile: df must be positive");
  if (q == 0.5) return 0;
  // Newton on the upper tail from the normal quantile, kept inside a bracket that bisection narrows
  // whenever a step would leave it.
  const double tail = q < 0.5 ? q : 1 - q;
  const double c = std::exp(std::lgamma(0.5 * (df + 1)) - std::lgamma(0.5 * df)) / std::sqrt(df * M_PI);
  const auto upper = [&](double t) { return student_t_two_sided_p(t, df) / 2; };  // P(T > t), t >= 0
  double lo = 0, hi = 1;
  while (upper(hi) > tail && hi < 1e12) lo = hi, hi *= 2;
  double x = std::clamp(normal_quantile(1 - tail), lo, hi);
  for (int i = 0; i < 100; ++i) {
    const double f = upper(x) - tail;
    if (f > 0) lo = x;
    else hi = x;
    if (std::fabs(f) <= 1e-15 * tail || hi - lo <= 1e-13 * std::max(1.0, hi)) break;
    const double pdf = c * std::pow(1 + x * x / df, -0.5 * (df + 1));
    double next = x + f / pdf;  // upper() decreases with slope -pdf
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    x = next;
  }
  return q < 0.5 ? -x : x;
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

double normal_quantile(double q) {
  if (!(q > 0 && q < 1)) throw std::invalid_argument("normal_quantile: q must lie in (0, 1)");
  // Bisection to a bracket of 1e-4, then Newton steps (the density is smooth and positive).
  double lo = -40, hi = 40;
  while (hi - lo > 1e-4) {
    const double mid = 0.5 * (lo + hi);
    (normal_cdf(mid) < q ? lo : hi) = mid;
  }
  double x = 0.5 * (lo + hi);
  for (int i = 0; i < 4; ++i) x -= (normal_cdf(x) - q) / (std::exp(-0.5 * x * x) / std::sqrt(2 * M_PI));
  return x;
}

namespace {

std::pair<double, double> mean_var(const std::vector<double>& v) {
  const double m = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  return {m, ss / double(v.size() - 1)};
}

}  // namespace

Difference mean_difference(const std::vector<double>& a, const std::vector<double>& b, bool paired) {
  if (a.size() < 2 || b.size() < 2) throw std::invalid_argument("mean_difference: both samples need at least 2 values");
  if (paired && a.size() != b.size()) throw std::invalid_argument("mean_difference: paired samples of different sizes");
  Difference d;
  d.paired = paired;
  d.n_a = int(a.size()), d.n_b = int(b.size());
  if (paired) {
    std::vector<double> diff(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) diff[i] = b[i] - a[i];
    const auto [m, v] = mean_var(diff);
    d.estimate = m;
    d.se = std::sqrt(v / double(diff.size()));
    d.df = double(diff.size() - 1);
  } else {
    const auto [ma, va] = mean_var(a);
    const auto [mb, vb] = mean_var(b);
    d.estimate = mb - ma;
    const double sa = va / double(a.size()), sb = vb / double(b.size());
    d.se = std::sqrt(sa + sb);
    const double den = (sa > 0 ? sa * sa / double(a.size() - 1) : 0.0) + (sb > 0 ? sb * sb / double(b.size() - 1) : 0.0);
    d.df = den > 0 ? (sa + sb) * (sa + sb) / den : double(a.size() + b.size() - 2);
  }
  if (!(d.se > 0)) {
    d.se = 0;
    d.t = d.estimate == 0 ? 0 : std::copysign(std::numeric_limits<double>::infinity(), d.estimate);
    d.p = d.estimate == 0 ? 1 : 0;
    d.lo95 = d.hi95 = d.lo90 = d.hi90 = d.estimate;
    return d;
  }
  d.t = d.estimate / d.se;
  d.p = student_t_two_sided_p(d.t, d.df);
  const double h95 = student_t_quantile(0.975, d.df) * d.se, h90 = student_t_quantile(0.95, d.df) * d.se;
  d.lo95 = d.estimate - h95, d.hi95 = d.estimate + h95;
  d.lo90 = d.estimate - h90, d.hi90 = d.estimate + h90;
  return d;
}

double tost_p(const Difference& d, double margin) {
  if (!(margin > 0)) throw std::invalid_argument("tost_p: the margin must be positive");
  if (d.se == 0) return std::fabs(d.estimate) < margin ? 0 : 1;
  // H0: difference <= -margin (rejected for large t) and H0: difference >= margin (rejected for small t).
  const double p_low = 1 - student_t_cdf((d.estimate + margin) / d.se, d.df);
  const double p_high = student_t_cdf((d.estimate - margin) / d.se, d.df);
  return std::max(p_low, p_high);
}

std::vector<double> bh_qvalues(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return p[i] < p[j]; });
  std::vector<double> q(m);
  double running = 1;
  for (std::size_t r = m; r-- > 0;) {
    running = std::min(running, p[order[r]] * double(m) / double(r + 1));
    q[order[r]] = running;
  }
  // Ties: the step-up minimum already gives them the q of the last of their group.
  return q;
}

double fisher_exact_p(int k1, int n1, int k2, int n2) {
  if (n1 < 0 || n2 < 0 || k1 < 0 || k2 < 0 || k1 > n1 || k2 > n2) throw std::invalid_argument("fisher_exact_p: counts out of range");
  const int k = k1 + k2, n = n1 + n2;
  // P(X = x) for X hypergeometric: x of the k "successes" fall in the first n1 draws.
  const auto log_choose = [](int a, int b) { return std::lgamma(a + 1.0) - std::lgamma(b + 1.0) - std::lgamma(a - b + 1.0); };
  const auto prob = [&](int x) { return std::exp(log_choose(n1, x) + log_choose(n2, k - x) - log_choose(n, k)); };
  const double observed = prob(k1);
  double p = 0;
  for (int x = std::max(0, k - n2); x <= std::min(k, n1); ++x) {
    const double px = prob(x);
    if (px <= observed * (1 + 1e-7)) p += px;
  }
  return std::min(1.0, p);
}

double t_test_power(double effect, double sd, int n_a, int n_b, double alpha) {
  if (n_a < 2 || n_b < 2) return 0;
  if (!(sd > 0)) return effect != 0 ? 1 : alpha;
  const double df = n_a + n_b - 2, se = sd * std::sqrt(1.0 / n_a + 1.0 / n_b);
  const double crit = student_t_quantile(1 - alpha / 2, df), shift = std::fabs(effect) / se;
  return (1 - student_t_cdf(crit - shift, df)) + student_t_cdf(-crit - shift, df);
}

double minimum_detectable_effect(double sd, int n_a, int n_b, double alpha, double power) {
  if (n_a < 2 || n_b < 2) return std::numeric_limits<double>::infinity();
  const double df = n_a + n_b - 2;
  return (student_t_quantile(1 - alpha / 2, df) + student_t_quantile(power, df)) * sd * std::sqrt(1.0 / n_a + 1.0 / n_b);
}

namespace {

// The first n in [2, cap] for which enough(n) holds (enough is monotone in n), or cap + 1.
template <class F>
int first_enough(F enough, int cap) {
  if (!enough(cap)) return cap + 1;
  int lo = 1, hi = cap;
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    (enough(mid) ? hi : lo) = mid;
  }
  return std::max(hi, 2);
}

}  // namespace

int seeds_for_power(double effect, double sd, double alpha, double power, int cap) {
  if (!(std::fabs(effect) > 0)) return cap + 1;
  return first_enough([&](int n) { return minimum_detectable_effect(sd, n, n, alpha, power) <= std::fabs(effect); }, cap);
}

double paired_minimum_detectable_effect(double sd_diff, int n, double alpha, double power) {
  if (n < 2) return std::numeric_limits<double>::infinity();
  const double df = n - 1;
  return (student_t_quantile(1 - alpha / 2, df) + student_t_quantile(power, df)) * sd_diff / std::sqrt(double(n));
}

int paired_seeds_for_power(double effect, double sd_diff, double alpha, double power, int cap) {
  if (!(std::fabs(effect) > 0)) return cap + 1;
  return first_enough([&](int n) { return paired_minimum_detectable_effect(sd_diff, n, alpha, power) <= std::fabs(effect); }, cap);
}

SequentialPlan obrien_fleming_plan(const std::vector<int>& stages, double alpha) {
  if (stages.empty()) throw std::invalid_argument("obrien_fleming_plan: no stages");
  for (std::size_t k = 0; k < stages.size(); ++k)
    if (stages[k] < 2 || (k && stages[k] <= stages[k - 1]))
      throw std::invalid_argument("obrien_fleming_plan: stages must increase from at least 2 seeds");
  SequentialPlan p;
  p.stages = stages;
  p.alpha = alpha;
  const double z = normal_quantile(1 - alpha / 2), last = stages.back();
  double before = 0;
  for (int n : stages) {
    const double spent = n == stages.back() ? alpha : 2 - 2 * normal_cdf(z / std::sqrt(n / last));
    p.spent.push_back(spent);
    p.increment.push_back(spent - before);
    before = spent;
  }
  return p;
}

std::vector<int> default_stages(int first, int max_seeds) {
  std::vector<int> grid{3, 5, 8, 12};
  while (grid.back() < max_seeds) grid.push_back(int(std::ceil(grid.back() * 1.5)));  // 18, 27, 41, ...
  std::vector<int> s{first};
  for (int n : grid)
    if (n > first && n < max_seeds) s.push_back(n);
  if (max_seeds > first) s.push_back(max_seeds);
  return s;
}

}  // namespace motionlab::report

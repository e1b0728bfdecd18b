#include "report/stats.hpp"

#include <cmath>
#include <limits>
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

}  // namespace motionlab::report

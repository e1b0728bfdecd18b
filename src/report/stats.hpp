// Significance of a row's difference to the baseline row of a report: Welch's unequal-variance t-test on
// the per-seed values, with the Student t distribution from the regularised incomplete beta function.
#pragma once

namespace motionlab::report {

// Regularised incomplete beta function I_x(a, b), a, b > 0, x in [0, 1].
double incomplete_beta(double a, double b, double x);

// P(|T| >= |t|) for Student's t with df > 0 degrees of freedom (df need not be an integer).
double student_t_two_sided_p(double t, double df);

struct WelchTest {
  double t = 0, df = 0, p = 1;
};

// Two samples given as mean, sample std (n - 1 normaliser) and size; both n >= 2. Two zero stds: p = 0
// when the means differ, 1 when they are equal.
WelchTest welch_t_test(double mean1, double std1, int n1, double mean2, double std2, int n2);

}  // namespace motionlab::report

#include "report/verdict.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

namespace motionlab::report {

namespace {

std::vector<RunValue> by_seed(std::vector<RunValue> v) {
  std::stable_sort(v.begin(), v.end(), [](const RunValue& a, const RunValue& b) { return a.seed < b.seed; });
  return v;
}

// The values a row contributes to the test: errors the logarithms of the floored values of the runs that
// moved, accuracies the values of every run. Seeds alongside, for pairing.
struct Sample {
  std::vector<double> x;
  std::vector<std::int64_t> seeds;
};

Sample sample_of(const std::vector<RunValue>& runs, bool error_metric) {
  Sample s;
  for (const auto& r : runs) {
    if (error_metric && r.collapsed) continue;
    s.x.push_back(error_metric ? std::log(std::max(r.value, kErrorFloor)) : r.value);
    s.seeds.push_back(r.seed);
  }
  return s;
}

struct Test {
  bool ok = false;
  Difference diff;
  double p = 1, tost = 1;
};

Test test_of(const std::vector<RunValue>& from, const std::vector<RunValue>& to, bool error_metric, bool unmixed, double margin_of_test) {
  Test t;
  const Sample a = sample_of(from, error_metric), b = sample_of(to, error_metric);
  if (a.x.size() < 2 || b.x.size() < 2) return t;
  const bool paired = unmixed && a.seeds == b.seeds;
  t.ok = true;
  t.diff = mean_difference(a.x, b.x, paired);
  t.p = t.diff.p;
  t.tost = tost_p(t.diff, margin_of_test);
  return t;
}

double mean_of(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()); }

double pooled_sd(const std::vector<double>& a, const std::vector<double>& b) {
  const auto ss = [](const std::vector<double>& v) {
    const double m = mean_of(v);
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return s;
  };
  return std::sqrt((ss(a) + ss(b)) / double(a.size() + b.size() - 2));
}

// The planned looks the rows have reached, each on the first n_k runs (by seed) of both rows: the smallest
// p and TOST p, each scaled by the look's share of alpha (O'Brien-Fleming).
void sequential_p(Inference& x, const std::vector<RunValue>& from, const std::vector<RunValue>& to, const SequentialPlan& plan,
                  bool error_metric, bool unmixed, double margin_of_test) {
  x.p = 1, x.tost = 1;
  for (std::size_t k = 0; k < plan.stages.size(); ++k) {
    const std::size_t n = std::size_t(plan.stages[k]);
    if (from.size() < n || to.size() < n) break;
    const std::vector<RunValue> fa(from.begin(), from.begin() + long(n)), tb(to.begin(), to.begin() + long(n));
    const Test look = test_of(fa, tb, error_metric, unmixed, margin_of_test);
    if (!look.ok) continue;
    ++x.looks;
    const double scale = plan.alpha / plan.increment[k];
    x.p = std::min({x.p, look.p * scale, 1.0});
    x.tost = std::min({x.tost, look.tost * scale, 1.0});
  }
}

// Power at the design of the test: paired on the spread of the per-seed differences, Welch on the pooled
// spread of the two rows; `target` is the effect to detect on the test's scale.
void add_power(Inference& x, const Sample& a, const Sample& b, bool error_metric, double target) {
  double mde = 0;
  if (x.diff.paired) {
    const double sd_diff = x.diff.se * std::sqrt(double(x.used_from));
    mde = paired_minimum_detectable_effect(sd_diff, x.used_from, kAlpha, kPower);
    x.seeds_needed = paired_seeds_for_power(target, sd_diff, kAlpha, kPower);
    x.seeds_needed_seen = paired_seeds_for_power(x.diff.estimate, sd_diff, kAlpha, kPower);
  } else {
    const double sd = pooled_sd(a.x, b.x);
    mde = minimum_detectable_effect(sd, x.used_from, x.used_to, kAlpha, kPower);
    x.seeds_needed = seeds_for_power(target, sd, kAlpha, kPower);
    x.seeds_needed_seen = seeds_for_power(x.diff.estimate, sd, kAlpha, kPower);
  }
  x.mde = error_metric ? std::expm1(mde) : mde;
}

}  // namespace

Inference infer(const ClaimData& c, const SequentialPlan* plan) {
  Inference x;
  const std::vector<RunValue> from = by_seed(c.from), to = by_seed(c.to);
  x.n_from = int(from.size()), x.n_to = int(to.size());
  for (const auto& r : from) x.collapsed_from += r.collapsed;
  for (const auto& r : to) x.collapsed_to += r.collapsed;
  x.collapse_p = fisher_exact_p(x.collapsed_from, x.n_from, x.collapsed_to, x.n_to);
  // Where the runs come from: one code version, thread count and CPU kind, or mixed.
  std::set<std::string> versions, cpus;
  std::set<int> threads;
  for (const auto* row : {&from, &to})
    for (const auto& r : *row) versions.insert(r.version), cpus.insert(r.cpu), threads.insert(r.threads);
  if (versions.size() > 1) x.mixed.push_back("code versions");
  if (threads.size() > 1) x.mixed.push_back("thread counts");
  if (cpus.size() > 1) x.mixed.push_back("CPU kinds");
  const bool unmixed = x.mixed.empty();
  x.log_scale = c.error_metric;
  x.expect = c.expect;

  const Sample a = sample_of(from, c.error_metric), b = sample_of(to, c.error_metric);
  x.used_from = int(a.x.size()), x.used_to = int(b.x.size());
  x.margin = c.margin;
  const double margin_of_test = c.error_metric ? std::log1p(c.margin) : c.margin * (a.x.empty() ? 0.0 : std::fabs(mean_of(a.x)));
  if (c.has_paper) {
    if (c.error_metric && c.paper_from > 0 && c.paper_to > 0) {
      x.has_paper_effect = true;
      x.paper_effect = c.paper_to / c.paper_from;
    } else if (!c.error_metric) {
      x.has_paper_effect = true;
      x.paper_effect = c.paper_to - c.paper_from;
    }
  }
  const double paper_on_test_scale =
      !x.has_paper_effect ? 0.0 : c.error_metric ? std::log(std::max(c.paper_to, kErrorFloor) / std::max(c.paper_from, kErrorFloor)) : x.paper_effect;
  x.testable = a.x.size() >= 2 && b.x.size() >= 2 && margin_of_test > 0;
  if (!x.testable) return x;

  const Test all = test_of(from, to, c.error_metric, unmixed, margin_of_test);
  x.diff = all.diff;
  if (c.error_metric) {
    x.effect = std::exp(x.diff.estimate), x.effect_lo = std::exp(x.diff.lo95), x.effect_hi = std::exp(x.diff.hi95);
  } else {
    x.effect = x.diff.estimate, x.effect_lo = x.diff.lo95, x.effect_hi = x.diff.hi95;
  }
  if (x.has_paper_effect && paper_on_test_scale != 0) x.effect_share = x.diff.estimate / paper_on_test_scale;

  if (!plan) {
    x.p = all.p, x.tost = all.tost, x.looks = 1;
  } else {
    sequential_p(x, from, to, *plan, c.error_metric, unmixed, margin_of_test);
  }
  if (!c.power) return x;
  add_power(x, a, b, c.error_metric,
            x.has_paper_effect && paper_on_test_scale != 0 ? std::fabs(paper_on_test_scale) : margin_of_test);
  return x;
}

void decide(std::vector<Inference*>& family, bool allow_mixed) {
  std::vector<Inference*> tested;
  std::vector<double> p, t;
  for (auto* x : family) {
    if (!x->testable) {
      x->verdict = x->n_from >= 2 && x->n_to >= 2 ? "undecided (collapsed)" : "pending";
      continue;
    }
    tested.push_back(x), p.push_back(x->p), t.push_back(x->tost);
  }
  const auto q = bh_qvalues(p), qt = bh_qvalues(t);
  for (std::size_t i = 0; i < tested.size(); ++i) {
    Inference& x = *tested[i];
    x.q = q[i], x.q_tost = qt[i];
    std::string v;
    if (x.q < kAlpha) v = (x.diff.estimate < 0 ? -1 : 1) == x.expect ? "reproduced" : "reversed";
    else if (x.q_tost < kAlpha) v = "equivalent";
    else v = "undecided";
    x.verdict = v;
    x.verdict_if_allowed.clear();
    if (!x.mixed.empty() && !allow_mixed) {
      x.verdict_if_allowed = v;
      x.verdict = "undecided (mixed runs)";
    }
  }
}

bool decided_alone(const Inference& x) { return x.testable && (x.p < kAlpha || x.tost < kAlpha); }

}  // namespace motionlab::report

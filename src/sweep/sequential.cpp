// `sweep run --until-decided` and `sweep plan --until-decided` (runner.hpp): seeds added in stages to the
// rows of undecided claims, with the group-sequential rule of report/stats.hpp.
#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <ostream>
#include <set>

#include "core/error.hpp"
#include "core/signals.hpp"
#include "report/claims.hpp"
#include "report/stats.hpp"
#include "store/store.hpp"
#include "sweep/runner.hpp"
#include "sweep/spec.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::sweep {

namespace {

std::string list_of(const std::vector<int>& v) {
  std::string s;
  for (int x : v) s += (s.empty() ? "" : ", ") + std::to_string(x);
  return s;
}

// The plan of a spec: its own seed count first (the first look), then the default stages up to max_seeds.
std::vector<int> stages_of(const RunnerOptions& o, const SweepSpec& spec) {
  const int first = int(spec.seeds.size());
  if (first < 2) throw InputError(o.spec.string() + ": seeds: --until-decided needs at least 2 seeds per row to start from");
  if (o.max_seeds < first)
    throw InputError("--max-seeds: " + std::to_string(o.max_seeds) + " is below the spec's own " + std::to_string(first) + " seeds per row");
  if (!spec.report.contains("claims") || !spec.report["claims"].is_array() || spec.report["claims"].empty())
    throw InputError(o.spec.string() + ": report.claims: --until-decided decides claims, and the spec lists none");
  return report::default_stages(first, o.max_seeds);
}

// The stored plan, set at the first --until-decided run and never changed (a look plan changed midway
// would not keep the error rate).
json plan_in_store(const RunnerOptions& o, store::Store& db, const SweepSpec& spec, const std::vector<int>& stages) {
  json stored = db.sweep_spec(spec.name);
  if (!stored.contains("sequential")) {
    stored["sequential"] = {{"stages", stages}, {"extra_seeds", json::object()}};
    db.set_sweep_spec(spec.name, stored);
  } else if (stored["sequential"].value("stages", json::array()) != json(stages)) {
    throw InputError("--max-seeds: sweep " + spec.name + " runs with the plan of looks at " +
                     list_of(stored["sequential"]["stages"].get<std::vector<int>>()) + " seeds per row, set by its first " +
                     "--until-decided run; --max-seeds " + std::to_string(o.max_seeds) + " would change it (give --max-seeds " +
                     std::to_string(stored["sequential"]["stages"].back().get<int>()) + ")");
  }
  return stored;
}

std::map<std::string, std::vector<std::int64_t>> seeds_per_row(store::Store& db, const std::string& sweep) {
  std::map<std::string, std::vector<std::int64_t>> out;
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db.handle(), "SELECT label, seed FROM sweep_runs WHERE sweep = ?1 ORDER BY seed", -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  while (sqlite3_step(s) == SQLITE_ROW) out[reinterpret_cast<const char*>(sqlite3_column_text(s, 0))].push_back(sqlite3_column_int64(s, 1));
  sqlite3_finalize(s);
  return out;
}

// Mean seconds of training and of training x threads (CPU seconds) of the sweep's done results.
std::pair<double, double> mean_run_seconds(store::Store& db, const std::string& sweep) {
  sqlite3_stmt* s = nullptr;
  db.prepare_sweep_results();
  sqlite3_prepare_v2(db.handle(),
                     "SELECT AVG(x.train_seconds), AVG(x.train_seconds * MAX(x.threads, 1)) FROM sweep_results w "
                     "JOIN results x ON x.run_id = w.run_id AND x.version = w.version WHERE w.sweep = ?1",
                     -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  std::pair<double, double> m{0, 0};
  if (sqlite3_step(s) == SQLITE_ROW) m = {sqlite3_column_double(s, 0), sqlite3_column_double(s, 1)};
  sqlite3_finalize(s);
  return m;
}

int stage_at_or_above(const std::vector<int>& stages, int n) {
  for (int k : stages)
    if (k >= n) return k;
  return stages.back();
}

struct Step {
  int claims = 0, undecided = 0, added = 0;
  std::map<std::string, int> target;  // row label -> seeds per row after the step
};

// The rows the next look needs: both rows of every claim not decided alone (pending ones wait for their
// runs) go to the first stage above the smaller of the two.
Step next_step(const report::SweepClaims& claims, const std::map<std::string, std::vector<std::int64_t>>& seeds,
               const std::vector<int>& stages) {
  Step st;
  const auto count = [&](const std::string& label) {
    auto it = seeds.find(label);
    return it == seeds.end() ? 0 : int(it->second.size());
  };
  for (const auto& c : claims.claims) {
    ++st.claims;
    if (c.verdict() == "pending" || report::decided_alone(c.inf)) continue;
    ++st.undecided;
    const int now = std::min(count(c.from), count(c.to));
    const auto next = std::upper_bound(stages.begin(), stages.end(), now);
    if (next == stages.end()) continue;  // at the last look
    for (const auto* label : {&c.from, &c.to}) st.target[*label] = std::max(st.target[*label], std::max(*next, count(*label)));
  }
  for (const auto& [label, n] : st.target) st.added += n - count(label);
  return st;
}

}  // namespace

RunnerSummary run_until_decided(const RunnerOptions& o, std::ostream& out) {
  const SweepSpec spec = read_sweep(o.spec);
  const std::vector<int> stages = stages_of(o, spec);
  if (fs::exists(o.db)) {  // a plan stored earlier must be this one
    store::Store db(o.db);
    if (const auto old = db.find_sweep_spec(spec.name); old && old->contains("sequential")) plan_in_store(o, db, spec, stages);
  }
  const auto t0 = std::chrono::steady_clock::now();
  RunnerSummary total;
  for (int round = 1;; ++round) {
    const RunnerSummary s = run(o);
    if (s.held_by != 0) return s;
    total.total = s.total, total.done = s.done, total.failed = s.failed, total.diverged = s.diverged;
    total.ran += s.ran, total.skipped += round == 1 ? s.skipped : 0;
    total.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    total.cpu_utilisation = s.cpu_utilisation;
    if (s.failed + s.diverged > 0) {
      out << "until-decided: " << s.failed + s.diverged << " run(s) failed or diverged; no seeds added (fix them, then run again)\n";
      return total;
    }
    store::Store db(o.db);
    json stored = plan_in_store(o, db, spec, stages);
    const auto claims = report::evaluate_claims(o.db, spec.name);
    const auto seeds = seeds_per_row(db, spec.name);
    const Step st = next_step(claims, seeds, stages);
    if (st.added == 0) {
      out << "until-decided: " << st.claims - st.undecided << " of " << st.claims << " claims decided";
      if (st.undecided) out << ", " << st.undecided << " undecided at the last look (" << stages.back() << " seeds per row)";
      out << "; looks at " << list_of(stages) << " seeds per row\n";
      return total;
    }
    const auto [mean_s, mean_cpu_s] = mean_run_seconds(db, spec.name);
    const double next_h = st.added * mean_s / std::max(1, o.jobs) / 3600.0, spent_h = total.wall_s / 3600.0;
    if (o.budget_hours > 0 && spent_h + next_h > o.budget_hours) {
      char b[200];
      std::snprintf(b, sizeof b, "%d more runs, about %.2f h after %.2f h", st.added, next_h, spent_h);
      out << "until-decided: the next stage (" << b << ") would pass --budget-hours " << o.budget_hours << "; stopping with "
          << st.undecided << " of " << st.claims << " claims undecided\n";
      return total;
    }
    // The new seeds: the next integers above the row's largest.
    json& extra = stored["sequential"]["extra_seeds"];
    std::string rows;
    for (const auto& [label, n] : st.target) {
      auto have = seeds.count(label) ? seeds.at(label) : std::vector<std::int64_t>{};
      std::int64_t next = have.empty() ? 0 : *std::max_element(have.begin(), have.end()) + 1;
      for (int k = int(have.size()); k < n; ++k) {
        if (next > kMaxSeed) throw InputError(o.spec.string() + ": seeds: no seed left below 2^31 for row '" + label + "'");
        extra[label].push_back(next++);
      }
      if (int(have.size()) < n) rows += (rows.empty() ? "" : "; ") + label + ": " + std::to_string(have.size()) + " -> " + std::to_string(n);
    }
    db.set_sweep_spec(spec.name, stored);
    out << "until-decided: " << st.undecided << " of " << st.claims << " claims undecided; adding " << st.added << " runs (" << rows << ")\n";
    out.flush();
    if (stop_requested()) return total;
  }
}

void plan_until_decided(const RunnerOptions& o, std::ostream& out) {
  const SweepSpec spec = read_sweep(o.spec);
  const std::vector<int> stages = stages_of(o, spec);
  plan(o, out);
  store::Store db(o.db);
  const auto claims = report::evaluate_claims(o.db, spec.name);
  const auto seeds = seeds_per_row(db, spec.name);
  const auto [mean_s, mean_cpu_s] = mean_run_seconds(db, spec.name);
  out << "until-decided: looks at " << list_of(stages) << " seeds per row\n";
  std::map<std::string, int> target;
  int undecided = 0;
  for (const auto& c : claims.claims) {
    if (c.verdict() == "pending") {
      out << "  pending:   " << c.text << " (" << c.metric << "): its rows' runs are not done; no estimate yet\n";
      continue;
    }
    if (report::decided_alone(c.inf)) continue;
    ++undecided;
    const int need = c.inf.testable ? c.inf.seeds_needed_seen : stages.back();
    const int stage = stage_at_or_above(stages, std::min(need, stages.back()));
    out << "  undecided: " << c.text << " (" << c.metric << "): 80 % power at the effect seen so far needs "
        << (need > 1000 ? std::string("over 1000") : std::to_string(need)) << " seeds per row -> look at " << stage << "\n";
    for (const auto* label : {&c.from, &c.to}) target[*label] = std::max(target[*label], stage);
  }
  int extra = 0;
  for (const auto& [label, n] : target) extra += std::max(0, n - int(seeds.count(label) ? seeds.at(label).size() : 0));
  char b[256];
  if (mean_s > 0)
    std::snprintf(b, sizeof b, "about %d more runs, %.2f CPU hours (%.0f s x threads per run, the mean of the runs done)", extra,
                  extra * mean_cpu_s / 3600.0, mean_cpu_s);
  else std::snprintf(b, sizeof b, "about %d more runs (no run done yet to time them)", extra);
  out << "until-decided: " << undecided << " of " << claims.claims.size() << " claims undecided; " << b << "\n";
}

}  // namespace motionlab::sweep

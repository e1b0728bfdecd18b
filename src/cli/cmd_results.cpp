// `motionlab results export`: the store's results as one table (docs/results.md) for users without SQL:
// CSV with a header line, or JSON lines; one row per sweep, run and split (or, --claims, per claim).
#include <CLI/CLI.hpp>

#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/cli.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"
#include "store/store.hpp"

namespace motionlab::cli {

struct ResultsExportOptions {
  std::string db = "results/motionlab.sqlite", format = "csv", sweep, split, out;
  bool claims = false;
};

int run_results_export(const ResultsExportOptions& o) {
  if (!std::filesystem::exists(o.db)) throw InputError(o.db + ": no results database");  // never creates one
  if (o.claims && !o.split.empty()) throw InputError("--split: not with --claims (a claim compares rows on the split its report reads)");
  if (!o.out.empty()) check_output_file(o.out, "--out");
  store::Store db(o.db);
  std::ostringstream text;
  const std::size_t rows = o.claims ? db.export_claims(text, o.format, o.sweep) : db.export_results(text, o.format, o.sweep, o.split);
  if (o.out.empty()) {
    std::cout << text.str();
  } else {
    write_file_atomic(o.out, text.str());  // whole or not at all
    std::cerr << o.out << ": " << rows << " rows\n";
  }
  return 0;
}

struct ResultsManifestOptions {
  std::string db = "results/motionlab.sqlite", out, base;
};

// A manifest written before (--base) keeps what this store lacks: a sweep it does not hold, the plan of one it
// holds without a plan, and the pin of a run it has no pin for (a store restored without the manifest, e.g.
// by an install that predates it; `collect --manifest` applies a pin only where its result is stored). The
// store's own plans and pins come first.
nlohmann::json merge_manifest(nlohmann::json m, const std::string& base) {
  nlohmann::json old;
  try {
    old = nlohmann::json::parse(read_file(base));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(base + ": not a JSON manifest (" + e.what() + ")");
  }
  if (!old.is_object() || old.value("format", "") != "motionlab-sweeps" || !old.contains("sweeps") || !old["sweeps"].is_array())
    throw InputError(base + ": format: expected a manifest of `motionlab results manifest`");
  std::map<std::string, nlohmann::json> by_name;
  for (auto& s : m["sweeps"]) by_name[s["name"].get<std::string>()] = s;
  for (const auto& o : old["sweeps"]) {
    if (!o.is_object() || !o.contains("name") || !o["name"].is_string()) throw InputError(base + ": sweeps: an entry without a name");
    const std::string name = o["name"];
    auto it = by_name.find(name);
    if (it == by_name.end()) {
      by_name[name] = o;
      continue;
    }
    auto& now = it->second;
    if (!now.contains("sequential") && o.contains("sequential")) now["sequential"] = o["sequential"];
    if (o.contains("pins") && o["pins"].is_object())
      for (const auto& [run, v] : o["pins"].items())
        if (!now["pins"].contains(run) && v.is_string()) now["pins"][run] = v;
  }
  m["sweeps"] = nlohmann::json::array();
  for (auto& [name, s] : by_name) m["sweeps"].push_back(s);  // by name, as the store lists them
  return m;
}

// Every sweep's record beside its run folders (store.hpp Store::manifest), for `sweep collect --manifest`.
int run_results_manifest(const ResultsManifestOptions& o) {
  if (!std::filesystem::exists(o.db)) throw InputError(o.db + ": no results database");  // never creates one
  if (!o.out.empty()) check_output_file(o.out, "--out");
  store::Store db(o.db);
  auto m = db.manifest();
  if (!o.base.empty()) m = merge_manifest(m, o.base);
  const std::string text = m.dump(1) + "\n";
  if (o.out.empty()) {
    std::cout << text;
  } else {
    write_file_atomic(o.out, text);
    std::size_t pins = 0;
    for (const auto& s : m["sweeps"]) pins += s["pins"].size();
    std::cerr << o.out << ": " << m["sweeps"].size() << " sweeps, " << pins << " pinned runs\n";
  }
  return 0;
}

void add_results_command(CLI::App& app, Action& action) {
  auto* r = app.add_subcommand("results", "The results store as a table: one row per sweep, run and split");
  r->require_subcommand(1);
  auto o = std::make_shared<ResultsExportOptions>();
  auto* e = r->add_subcommand("export", "Every finished run's config axes and metrics as CSV or JSON lines (docs/results.md)");
  e->add_option("--format", o->format, "csv or jsonl")->capture_default_str()->check(CLI::IsMember({"csv", "jsonl"}));
  e->add_option("--sweep", o->sweep, "Only this sweep");
  e->add_option("--split", o->split, "Only this split (val, test)")->check(CLI::IsMember({"val", "test"}));
  e->add_option("--out", o->out, "File to write (default: standard output)");
  e->add_flag("--claims", o->claims, "The claims instead: one row per claim and metric, as the last `motionlab report` decided them");
  e->add_option("--db", o->db, "Results database")->capture_default_str();
  e->callback([&action, o] { action = [o] { return run_results_export(*o); }; });
  auto mo = std::make_shared<ResultsManifestOptions>();
  auto* m = r->add_subcommand("manifest",
                              "Every sweep's spec file, --until-decided plan and pinned code versions as JSON "
                              "(scripts/results.sh archive; read back by `sweep collect --manifest`)");
  m->add_option("--out", mo->out, "File to write (default: standard output)");
  m->add_option("--base", mo->base,
                "A manifest written before: its sweeps, plans and pins stay where this store has none (scripts/results.sh "
                "passes the committed one)")
      ->check(CLI::ExistingFile);
  m->add_option("--db", mo->db, "Results database")->capture_default_str();
  m->callback([&action, mo] { action = [mo] { return run_results_manifest(*mo); }; });
}

}  // namespace motionlab::cli

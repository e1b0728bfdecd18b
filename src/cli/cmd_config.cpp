// `motionlab config show|keys|reindex`: the resolved canonical config and its run id / group id; the key
// reference; run folders moved to the ids their configs have under the current canonical form.
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/cli.hpp"
#include "config/experiment.hpp"
#include "config/reindex.hpp"
#include "data/prepare.hpp"

namespace motionlab::cli {

struct ConfigShowOptions {
  std::string file;
  std::vector<std::string> overrides;
  bool json = false;
};

int run_config_show(const ConfigShowOptions& opt) {
  const auto r = config::resolve_experiment(opt.file, opt.overrides);
  if (opt.json) {
    nlohmann::json out = r.full;
    std::cout << out.dump(2) << "\n";
  } else {
    nlohmann::json hashed = r.canonical;
    std::cout << "# resolved config of " << opt.file << " (sorted keys, defaults filled in)\n";
    std::cout << config::to_yaml(hashed);
    nlohmann::json runtime = nlohmann::json::object();
    runtime["runtime"] = r.full["runtime"];
    std::cout << "# runtime-only, not part of the run id:\n" << config::to_yaml(runtime);
    if (!r.unread.empty()) {
      std::cout << "# not read by method " << r.config.method << ", not part of the run id:";
      for (const auto& k : r.unread) std::cout << " " << k;
      std::cout << "\n";
    }
  }
  std::cout << "run_id: " << r.run_id << "\n";
  std::cout << "group_id: " << r.group_id << "\n";
  return 0;
}

struct ReindexOptions {
  std::string runs_dir = "results/runs";
  bool dry_run = false;
};

int run_config_reindex(const ReindexOptions& o) {
  const auto r = config::reindex_runs(o.runs_dir, o.dry_run, [](const config::ResolvedExperiment& e) {
    return data::data_config_hash(e.config.data, e.config.data.dataset, e.config.data.version);
  });
  for (const auto& m : r.moves) {
    if (!m.skipped.empty()) std::cout << "kept   " << m.from << ": " << m.skipped << (m.to.empty() ? "" : " (" + m.to + ")") << "\n";
    else std::cout << (o.dry_run ? "would move " : "moved  ") << m.from << " -> " << m.to << "\n";
  }
  std::cout << o.runs_dir << ": " << r.moved << (o.dry_run ? " to move, " : " moved, ") << r.unchanged << " unchanged, "
            << r.skipped << " kept where they are\n";
  if (r.moved > 0 && !o.dry_run) std::cout << "`motionlab sweep collect SPEC` imports them into the results database\n";
  return 0;
}

int run_config_keys() {
  for (const auto& k : config::list_keys<config::ExperimentConfig>()) {
    std::cout << k.key << " = " << k.default_json << "  (" << k.type << (k.runtime ? ", runtime-only" : "") << ")";
    if (!k.help.empty()) std::cout << "  " << k.help;
    std::cout << "\n";
  }
  return 0;
}

void add_config_command(CLI::App& app, Action& action) {
  auto* cfg = app.add_subcommand("config", "Inspect experiment configs");
  cfg->require_subcommand(1);

  auto opt = std::make_shared<ConfigShowOptions>();
  auto* show = cfg->add_subcommand(
      "show", "Print the resolved config (base: chain merged, overrides applied, defaults filled) and its ids");
  show->add_option("config", opt->file, "Experiment YAML file")->required();
  show->add_option("overrides", opt->overrides, "dotted.key=value overrides, applied in order");
  show->add_flag("--json", opt->json, "Print JSON (all keys, runtime included) instead of YAML");
  show->callback([&action, opt] { action = [opt] { return run_config_show(*opt); }; });

  auto* keys = cfg->add_subcommand("keys", "List every config key with its type, default and meaning");
  keys->callback([&action] { action = [] { return run_config_keys(); }; });

  auto ro = std::make_shared<ReindexOptions>();
  auto* reindex = cfg->add_subcommand(
      "reindex", "Move run folders to the run ids their configs have now (after keys left the canonical form)");
  reindex->add_option("--runs-dir", ro->runs_dir, "Run folders")->capture_default_str();
  reindex->add_flag("--dry-run", ro->dry_run, "Only list what would move");
  reindex->callback([&action, ro] { action = [ro] { return run_config_reindex(*ro); }; });
}

}  // namespace motionlab::cli

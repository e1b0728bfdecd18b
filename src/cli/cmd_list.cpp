// `motionlab list`: every registry and its names (the torch-free catalogues: no network is built).
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/cli.hpp"
#include "core/profiles.hpp"
#include "core/registry.hpp"
#include "data/synth/synth.hpp"
#include "config/loss_options.hpp"
#include "config/methods.hpp"
#include "config/models.hpp"
#include "geometry/ground.hpp"

namespace motionlab::cli {

struct ListOptions {
  std::string kind;
};

int run_list(const ListOptions& opt) {
  // Make sure the built-in registries are registered.
  profiles();
  loss::penalty_catalog();
  loss::loss_presets();
  config::model_catalog();
  config::method_catalog();
  geometry::ground_segmenters();
  data::synth::synth_profiles();
  bool any = false;
  for (const auto& l : all_listings()) {
    if (!opt.kind.empty() && l.kind != opt.kind) continue;
    any = true;
    std::cout << l.kind << ":\n";
    std::size_t width = 0;
    for (const auto& [name, desc] : l.entries) width = std::max(width, name.size());
    for (const auto& [name, desc] : l.entries)
      std::cout << "  " << name << std::string(width - name.size() + 2, ' ') << desc << "\n";
  }
  if (!any) {
    std::vector<std::string> kinds;
    for (const auto& l : all_listings()) kinds.push_back(l.kind);
    throw InputError("list: unknown registry '" + opt.kind + "'; valid: " + join(kinds, ", "));
  }
  return 0;
}

void add_list_command(CLI::App& app, Action& action) {
  auto opt = std::make_shared<ListOptions>();
  auto* sub = app.add_subcommand("list", "Print the registered names (profiles, penalties, losses, ...)");
  sub->add_option("kind", opt->kind, "Only this registry");
  sub->callback([&action, opt] { action = [opt] { return run_list(*opt); }; });
}

}  // namespace motionlab::cli

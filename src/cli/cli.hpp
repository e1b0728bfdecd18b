// The command-line front end: run_cli parses arguments with CLI11 and dispatches to one subcommand file.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace motionlab::cli {

// Returns the process exit code: 0 ok, 1 runtime failure, 2 bad usage or bad input.
int run_cli(const std::vector<std::string>& args);

// The arguments run_cli was called with (argv[0] first).
const std::vector<std::string>& command_line();

// Each subcommand file adds its parser to the app and sets `action` when selected.
using Action = std::function<int()>;
void add_list_command(CLI::App& app, Action& action);
void add_config_command(CLI::App& app, Action& action);
void add_loss_command(CLI::App& app, Action& action);
void add_model_command(CLI::App& app, Action& action);
void add_data_command(CLI::App& app, Action& action);
void add_eval_command(CLI::App& app, Action& action);
void add_eval_run_options(CLI::App& eval, Action& action);
void add_train_command(CLI::App& app, Action& action);
void add_sweep_commands(CLI::App& app, Action& action);
void add_results_command(CLI::App& app, Action& action);

}  // namespace motionlab::cli

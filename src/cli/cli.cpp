#include "cli/cli.hpp"
#include "cli/runtime.hpp"
#include "cli/validators.hpp"

#include <CLI/CLI.hpp>
#include <iostream>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/process.hpp"
#include "core/cpu.hpp"
#include "core/provenance.hpp"
#include "core/strings.hpp"
#include "core/threads.hpp"

namespace motionlab::cli {

namespace {

// For a parse error: the first word that names no subcommand where a subcommand is required, as one line
// naming the word and the choices ("" when the command words are all known). CLI11 itself reports such a
// word only as "A subcommand is required".
std::string unknown_subcommand(CLI::App& app, const std::vector<std::string>& args) {
  CLI::App* cur = &app;
  std::string path = "motionlab";
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--") return "";
    if (a.size() > 1 && a[0] == '-') {
      if (a.find('=') != std::string::npos) continue;
      for (CLI::App* scope = cur; scope; scope = scope->get_parent()) {
        if (const CLI::Option* opt = scope->get_option_no_throw(a)) {
          if (opt->get_type_size_max() > 0) ++i;  // the option's value
          break;
        }
      }
      continue;
    }
    if (cur->get_require_subcommand_min() == 0) return "";
    CLI::App* next = nullptr;
    std::string names;
    for (CLI::App* sub : cur->get_subcommands([](CLI::App*) { return true; })) {
      if (sub->check_name(a)) next = sub;
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!next) return "unknown subcommand '" + a + "' of '" + path + "' (one of: " + names + ")";
    cur = next;
    path += " " + a;
  }
  return "";
}

std::vector<std::string> g_command_line;

}  // namespace

const std::vector<std::string>& command_line() { return g_command_line; }

int run_cli(const std::vector<std::string>& args) {
  tune_allocator();
  g_command_line = args;
  CLI::App app{
      "motionlab: weakly and self-supervised class-agnostic motion prediction from LiDAR BEV maps "
      "(WeakMotion-FB/NG, SelfMotion-NG, RCCD), with sweeps, a results store and paper-style reports.",
      "motionlab"};
  app.require_subcommand(1);
  app.set_version_flag(
      "--version", [] { return version_line() + "\n" + devices_line() + "\ncpu: " + cpu_info().summary(); },
      "Print the version (git sha, LibTorch) and what this build trains on, and exit");
  bool verbose = false;
  std::string log_level = "info";
  app.add_flag("-v,--verbose", verbose, "Debug logging and full error details");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")->capture_default_str();
  int threads = 0;
  app.add_option("--threads", threads, "Cores to use (0 = $MOTIONLAB_THREADS, else all)")
      ->check(integer_in(0, 4096))
      ->capture_default_str();

  Action action;
  add_list_command(app, action);
  add_config_command(app, action);
  add_loss_command(app, action);
  add_model_command(app, action);
  add_data_command(app, action);
  add_eval_command(app, action);
  add_train_command(app, action);
  add_sweep_commands(app, action);
  add_results_command(app, action);

  try {
    std::vector<std::string> rev(args.rbegin(), args.rend() - 1);
    app.parse(rev);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const std::string unknown = unknown_subcommand(app, args);
    std::cerr << "error: " << (unknown.empty() ? std::string(e.what()) : unknown) << " (see motionlab --help)\n";
    return int(ExitCode::kBadInput);
  }

  // Arguments become paths, keys and JSON: bytes that are no UTF-8 are refused here, by position, rather
  // than as a JSON library's exception later.
  for (std::size_t i = 1; i < args.size(); ++i)
    if (const auto bad = find_invalid_utf8(args[i])) {
      std::cerr << "error: argument " << i << " ('" << one_line(args[i].substr(0, *bad)) << "...') is not valid UTF-8 at byte " << *bad
                << " (paths, keys and values must be UTF-8)\n";
      return int(ExitCode::kBadInput);
    }

  try {
    init_logging(verbose ? "debug" : log_level);
    ThreadBudget::set_command_line(threads);
    init_runtime(threads);
    return action ? action() : int(ExitCode::kBadInput);
  } catch (const Error& e) {
    // one_line: a message that carries a user's text (a key, a path) stays one line whatever it holds.
    std::cerr << "error: " << one_line(e.what()) << "\n";
    return int(e.code());
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory\n";
    return int(ExitCode::kRuntime);
  } catch (const std::exception& e) {
    const std::string t = torch_error(e, verbose);
    std::cerr << "error: " << (t.empty() ? one_line(e.what()) : t) << "\n";
    return int(ExitCode::kRuntime);
  }
}

}  // namespace motionlab::cli

// `motionlab loss eval`: evaluates a loss on npy inputs and writes its value, terms and gradient, so that
// any implementation (the Python reference included) can be compared against this one. The parser
// (torch-free); the command is in cmd_loss_torch.cpp.
#include <CLI/CLI.hpp>

#include "cli/cli.hpp"
#include "cli/torch_commands.hpp"

namespace motionlab::cli {

void add_loss_command(CLI::App& app, Action& action) {
  auto* loss_cmd = app.add_subcommand("loss", "Evaluate losses on npy inputs");
  loss_cmd->require_subcommand(1);
  auto opt = std::make_shared<LossEvalOptions>();
  auto* eval = loss_cmd->add_subcommand(
      "eval", "Loss value, terms and gradient on pc_past/pc_current/pc_future/disp_pred/non_empty_map.npy "
              "(fgbg_seg: fgbg_logits/pc_current/point_labels.npy)");
  eval->add_option("--loss", opt->loss, "Loss preset (motionlab list loss) or fgbg_seg")->required();
  eval->add_option("--inputs", opt->inputs, "Folder of input .npy files")->required();
  eval->add_option("--out", opt->out, "RESULT.json; grad.npy is written beside it")->required();
  eval->add_option("overrides", opt->overrides, "key=value options: epoch=N, penalty.name=..., x_range=[..], ...");
  eval->callback([&action, opt] { action = [opt] { return run_loss_eval(*opt); }; });
}

}  // namespace motionlab::cli

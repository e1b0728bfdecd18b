// `motionlab model summary|import|run`: layer tables, import of reference checkpoints, inference on npy.
// The parser (torch-free); the commands are in cmd_model_torch.cpp.
#include <CLI/CLI.hpp>

#include "cli/cli.hpp"
#include "cli/torch_commands.hpp"

namespace motionlab::cli {

void add_model_command(CLI::App& app, Action& action) {
  auto* m = app.add_subcommand("model", "Networks: layer tables, reference checkpoint import, inference");
  m->require_subcommand(1);

  auto so = std::make_shared<ModelSummaryOptions>();
  auto* summary = m->add_subcommand("summary", "Layer table, output shapes and the parameter count");
  summary->add_option("--model", so->model, "Network (motionlab list model)")->required();
  summary->add_option("--profile", so->profile, "Size profile: paper, cpu, tiny")->capture_default_str();
  summary->callback([&action, so] { action = [so] { return run_model_summary(*so); }; });

  auto io = std::make_shared<ModelImportOptions>();
  auto* imp = m->add_subcommand("import", "Import a reference PyTorch checkpoint (state_dict, strict keys and shapes)");
  imp->add_option("--from", io->from, "Reference .pth (torch.save zip)")->required();
  imp->add_option("--model", io->model, "Network the checkpoint holds")->required();
  imp->add_option("--out", io->out, "motionlab checkpoint to write")->required();
  imp->add_option("--profile", io->profile, "Size profile of the network")->capture_default_str();
  imp->callback([&action, io] { action = [io] { return run_model_import(*io); }; });

  auto ro = std::make_shared<ModelRunOptions>();
  auto* run = m->add_subcommand("run", "Run a network in eval mode on a (T, H, W, C) BEV .npy");
  run->add_option("--model", ro->model, "Network")->required();
  run->add_option("--weights", ro->weights, "motionlab checkpoint")->required();
  run->add_option("--input", ro->input, "BEV occupancy .npy, uint8 or float32, oldest frame first")->required();
  run->add_option("--out", ro->out, "Folder for disp.npy and fgbg.npy")->required();
  run->add_flag("--fold-bn", ro->fold_bn, "Fold BatchNorm into the convolutions (same outputs to ~1e-7, ~4% faster)");
  run->add_flag("--bf16", ro->bf16, "bf16 autocast of the convolutions (~1.4x faster; outputs change by ~1e-3)");
  run->callback([&action, ro] { action = [ro] { return run_model_run(*ro); }; });
}

}  // namespace motionlab::cli

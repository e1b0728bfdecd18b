// `motionlab loss eval`: evaluates a loss on npy inputs and writes its value, terms and gradient, so that
// any implementation (the Python reference included) can be compared against this one. The command
// (motionlab-torch); its parser is in cmd_loss.cpp.
#include <filesystem>
#include <iostream>

#include "cli/cli.hpp"
#include "cli/torch_commands.hpp"
#include "loss/loss_call.hpp"
#include "core/fs.hpp"
#include "core/npy_torch.hpp"
#include "loss/motion_loss.hpp"
#include "loss/seg_loss.hpp"

namespace fs = std::filesystem;

namespace motionlab::cli {

namespace {

torch::Tensor load(const fs::path& dir, const std::string& name, bool required = true) {
  const fs::path p = dir / (name + ".npy");
  if (!fs::exists(p)) {
    if (!required) return torch::Tensor();
    throw InputError(p.string() + ": no such file (loss eval reads " + name + ".npy from --inputs)");
  }
  return read_npy_tensor(p);
}

torch::Tensor float_points(const torch::Tensor& t, const fs::path& dir, const std::string& name) {
  if (!t.defined()) return t;
  if (t.dim() != 2 || t.size(1) != 3)
    throw InputError((dir / (name + ".npy")).string() + ": expected shape (N, 3), got " + c10::str(t.sizes()));
  return t.to(torch::kFloat32);
}

}  // namespace

int run_loss_eval(const LossEvalOptions& opt) {
  check_output_file(opt.out, "--out");  // before any work: a folder for --out once kept grad.npy
  const bool seg = opt.loss == "fgbg_seg";
  const loss::LossCallConfig cfg = loss::loss_call_config(opt.loss, opt.overrides, "loss eval");
  const data::BevGrid grid = cfg.grid();
  const fs::path in(opt.inputs);
  if (!fs::is_directory(in)) throw InputError(opt.inputs + ": --inputs must be a folder of .npy files");

  torch::Tensor input, value;
  nlohmann::json terms = nlohmann::json::object();
  int skipped = 0;
  const torch::Tensor current = float_points(load(in, "pc_current"), in, "pc_current");
  if (seg) {
    torch::Tensor logits = load(in, "fgbg_logits").to(torch::kFloat32);
    const bool unbatched = logits.dim() == 3;
    if (unbatched) logits = logits.unsqueeze(0);
    logits.requires_grad_(true);
    input = logits;
    loss::SegLossSample s{current, load(in, "point_labels"), 1.0};
    value = loss::fgbg_seg_loss(logits, {s}, cfg.alpha_bg, grid);
    terms["seg"] = value.item<double>();
  } else {
    torch::Tensor disp = load(in, "disp_pred").to(torch::kFloat32);
    if (disp.dim() == 3) disp = disp.unsqueeze(0);
    if (disp.dim() != 4 || disp.size(0) != 1)
      throw InputError((in / "disp_pred.npy").string() + ": expected (2, H, W) or (1, 2, H, W), got " +
                       c10::str(disp.sizes()));
    disp.requires_grad_(true);
    input = disp;
    loss::MotionLossSample s;
    s.past = float_points(load(in, "pc_past"), in, "pc_past");
    s.current = current;
    s.future = float_points(load(in, "pc_future"), in, "pc_future");
    s.static_points = float_points(load(in, "pc_static", false), in, "pc_static");
    s.non_empty = load(in, "non_empty_map", cfg.loss.combination == "cvpr_ccd");
    const auto r = loss::motion_loss(disp, {s}, cfg.loss, grid, cfg.epoch, at::get_num_threads());
    value = r.total;
    for (const auto& [k, v] : r.terms) terms[k] = v;
    skipped = r.skipped_samples;
  }
  value.backward();
  torch::Tensor grad = input.grad();
  const fs::path in_file = in / (seg ? "fgbg_logits.npy" : "disp_pred.npy");
  const NpyArray original = read_npy(in_file);
  grad = grad.reshape(original.shape);

  nlohmann::json result;
  result["loss"] = value.item<double>();
  result["grad_abs_sum"] = grad.to(torch::kFloat64).abs().sum().item<double>();
  result["terms"] = terms;
  result["skipped_samples"] = skipped;
  result["loss_name"] = opt.loss;
  result["options"] = config::to_json(cfg, false);

  const fs::path out(opt.out);
  const fs::path grad_path = (out.has_parent_path() ? out.parent_path() : fs::path(".")) / "grad.npy";
  check_output_file(grad_path, "--out (grad.npy beside it)");
  write_npy_tensor(grad_path, grad);
  write_file_atomic(out, result.dump(2) + "\n");
  std::cout << "loss " << result["loss"].get<double>() << ", grad_abs_sum " << result["grad_abs_sum"].get<double>()
            << " -> " << out.string() << "\n";
  return 0;
}

}  // namespace motionlab::cli

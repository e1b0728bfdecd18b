// `motionlab model summary|import|run`: layer tables, import of reference checkpoints, inference on npy.
// The commands (motionlab-torch); their parser is in cmd_model.cpp.
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "cli/cli.hpp"
#include "cli/torch_commands.hpp"
#include "core/fs.hpp"
#include "core/npy_torch.hpp"
#include "core/profiles.hpp"
#include "model/checkpoint.hpp"

namespace fs = std::filesystem;

namespace motionlab::cli {

namespace {

model::ModelOptions profile_options(const std::string& profile) {
  const Profile& p = profiles().get(profile);
  model::ModelOptions o;
  o.width = p.width;
  o.height_channels = p.height_bins;
  o.grid_h = o.grid_w = p.grid;
  return o;
}

// Output resolution and frame count of each layer, from the architecture (spec section 5).
std::string layer_shape(const std::string& name, const model::ModelOptions& o, std::int64_t channels) {
  int down = 1;
  int frames = 1;
  auto starts = [&](const char* p) { return name.rfind(p, 0) == 0; };
  const bool seq = o.frames > 1;
  if (starts("stpn.conv_pre") || starts("stpn.bn_pre")) down = 1, frames = o.frames;
  else if (starts("stpn.conv1_") || starts("stpn.bn1_")) down = 2, frames = o.frames;
  else if (starts("stpn.conv3d_1")) down = 2, frames = 3;
  else if (starts("stpn.conv2_") || starts("stpn.bn2_")) down = 4, frames = seq ? 3 : 1;
  else if (starts("stpn.conv3d_2")) down = 4, frames = 1;
  else if (starts("stpn.conv3_") || starts("stpn.bn3_") || starts("stpn.conv5_") || starts("stpn.bn5_")) down = 8;
  else if (starts("stpn.conv4_") || starts("stpn.bn4_")) down = 16;
  else if (starts("stpn.conv6_") || starts("stpn.bn6_")) down = 4;
  else if (starts("stpn.conv7_") || starts("stpn.bn7_")) down = 2;
  std::ostringstream s;
  s << "(" << frames << ", " << channels << ", " << o.grid_h / down << ", " << o.grid_w / down << ")";
  return s.str();
}

}  // namespace

int run_model_summary(const ModelSummaryOptions& opt) {
  model::Network net = model::make_network(opt.model, profile_options(opt.profile));
  const auto& o = net->options();
  std::cout << opt.model << " (profile " << opt.profile << ": input " << o.frames << " x " << o.grid_h << " x "
            << o.grid_w << " x " << o.height_channels << ", width x" << o.width << ")\n";
  std::cout << std::left << std::setw(28) << "layer" << std::setw(14) << "type" << std::setw(24)
            << "output (T, C, H, W)" << std::right << std::setw(12) << "parameters" << "\n";
  for (const auto& item : net->named_modules("", false)) {
    const auto& m = item.value();
    if (!m->children().empty()) continue;
    std::int64_t params = 0;
    for (const auto& p : m->parameters(false)) params += p.numel();
    std::string type = m->name();
    const auto pos = type.rfind("::");
    if (pos != std::string::npos) type = type.substr(pos + 2);
    if (type.size() > 4 && type.substr(type.size() - 4) == "Impl") type = type.substr(0, type.size() - 4);
    std::int64_t channels = 0;
    for (const auto& p : m->named_parameters(false))
      if (p.key() == "weight") channels = p.value().size(0);
    std::cout << std::left << std::setw(28) << item.key() << std::setw(14) << type << std::setw(24)
              << layer_shape(item.key(), o, channels) << std::right << std::setw(12) << params << "\n";
  }
  // The network outputs, measured by running it once on zeros in eval mode.
  net->eval();
  torch::NoGradGuard ng;
  const auto out = net->forward(torch::zeros({1, o.frames, o.grid_h, o.grid_w, o.height_channels}));
  if (out.disp.defined()) std::cout << "output disp: " << c10::str(out.disp.sizes()) << "\n";
  if (out.fgbg.defined()) std::cout << "output fgbg: " << c10::str(out.fgbg.sizes()) << "\n";
  std::cout << "parameters: " << model::parameter_count(*net) << "\n";
  return 0;
}

int run_model_import(const ModelImportOptions& opt) {
  check_output_file(opt.out, "--out");
  model::Network net = model::make_network(opt.model, profile_options(opt.profile));
  model::import_reference_state(opt.from, *net);
  model::save_checkpoint(opt.out, *net, {{"imported_from", fs::absolute(opt.from).string()}});
  std::cout << "imported " << model::state_dict(*net).size() << " tensors of " << opt.model << " from " << opt.from
            << " -> " << opt.out << "\n";
  return 0;
}

int run_model_run(const ModelRunOptions& opt) {
  auto loaded = model::load_checkpoint(opt.weights, opt.model);
  const NpyArray a = read_npy(opt.input);
  if (a.dtype != DType::kUInt8 && a.dtype != DType::kFloat32)
    throw InputError(opt.input + ": expected uint8 or float32 occupancy, got " + dtype_name(a.dtype));
  require_finite(a, opt.input);
  const auto& o = loaded.net->options();
  if (a.shape.size() != 4 || a.shape[0] != o.frames || a.shape[3] != o.height_channels)
    throw InputError(opt.input + ": expected shape (" + std::to_string(o.frames) + ", H, W, " +
                     std::to_string(o.height_channels) + ") for " + opt.model + ", got " + shape_string(a.shape));
  const torch::Tensor bev = to_tensor(a).to(torch::kFloat32).unsqueeze(0);
  loaded.net->eval();
  model::FastPath fast;
  fast.fold_bn = opt.fold_bn;
  loaded.net->set_fast_path(fast);
  c10::InferenceMode guard;
  const model::NetOutput out = model::forward_in_precision(*loaded.net, bev, opt.bf16);
  fs::create_directories(opt.out);
  if (out.disp.defined()) write_npy_tensor(fs::path(opt.out) / "disp.npy", out.disp.squeeze(0));
  if (out.fgbg.defined()) write_npy_tensor(fs::path(opt.out) / "fgbg.npy", out.fgbg.squeeze(0));
  std::cout << "wrote" << (out.disp.defined() ? " disp.npy" : "") << (out.fgbg.defined() ? " fgbg.npy" : "")
            << " to " << opt.out << "\n";
  return 0;
}

}  // namespace motionlab::cli

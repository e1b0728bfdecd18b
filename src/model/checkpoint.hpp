// motionlab checkpoints (a LibTorch archive: every parameter and buffer by its reference key name, a JSON
// "meta" record with the model name and options, optionally the optimizer state) and the import of
// reference PyTorch checkpoints.
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "model/networks.hpp"

namespace motionlab::model {

nlohmann::json options_to_json(const ModelOptions& o);
ModelOptions options_from_json(const nlohmann::json& j, const std::string& where);

// Parameters and buffers by state_dict key (no `module.` prefix), in registration order.
std::vector<std::pair<std::string, torch::Tensor>> state_dict(const torch::nn::Module& m);

// Writes atomically. `extra` is merged into the meta record (epoch, run id, ...).
void save_checkpoint(const std::filesystem::path& path, NetworkImpl& net, const nlohmann::json& extra = {},
                     torch::optim::Optimizer* optimizer = nullptr);

struct LoadedNetwork {
  Network net;
  nlohmann::json meta;
};
// Builds the network the checkpoint describes and loads it strictly. `expected_model` (if not empty) must
// match the stored model name. The optimizer state is restored when `optimizer` is given and stored.
LoadedNetwork load_checkpoint(const std::filesystem::path& path, const std::string& expected_model = "");
bool load_optimizer_state(const std::filesystem::path& path, torch::optim::Optimizer& optimizer);

// Loads a reference state dict (keys with or without `module.`) into `net`, checking every key and shape.
void import_reference_state(const std::filesystem::path& ref, NetworkImpl& net);

}  // namespace motionlab::model

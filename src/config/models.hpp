// The catalogue of networks (model.name), torch-free: the names a config may give, checked with
// did-you-mean by `config show` and `sweep plan`, and their descriptions for `motionlab list model`. Each
// network is built in src/model/networks.cpp under the same name (a test checks that both hold the same names).
#pragma once

#include <string>
#include <vector>

#include "core/registry.hpp"

namespace motionlab::config {

struct ModelTraits {};
const Registry<ModelTraits>& model_catalog();
std::vector<std::string> model_names();

}  // namespace motionlab::config

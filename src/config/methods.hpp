// The catalogue of training methods: each method's name, one-line description and what the config layer
// must know of it (the networks it trains, whether it has a PreSegNet stage). The config's `method` choices
// and `motionlab list method` come from here; each method's behaviour (which points supervise it, how a
// batch is built, its loss, what it evaluates) is one file under src/train/methods/, registered under the
// same name in src/train/methods/registry.cpp (a test checks that both hold the same names).
#pragma once

#include <string>
#include <vector>

#include "core/registry.hpp"

namespace motionlab::config {

struct MethodTraits {
  std::vector<std::string> networks;  // model.name values it trains; the first is the method's own
  bool presegnet_stage = false;       // reads train.stage1_* and train.presegnet_bn_train_mode
};
const Registry<MethodTraits>& method_catalog();
// A method added from outside the tree (train::register_method): its catalogue entry. logic_error for a
// name in use.
void add_method_to_catalog(const std::string& name, const std::string& description, const MethodTraits& traits);

}  // namespace motionlab::config

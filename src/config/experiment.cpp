#include "config/experiment.hpp"

#include <sstream>

#include "config/methods.hpp"
#include "core/sha256.hpp"

namespace motionlab::config {

bool method_has_presegnet_stage(const std::string& method) {
  return method_catalog().contains(method) && method_catalog().get(method).presegnet_stage;
}

namespace {

// The canonical loss section: a preset's name when the resolved options are that preset's (the form every
// result recorded before the option keys existed has), else the options themselves without a preset name.
void canonical_loss(const LossConfig& l, nlohmann::json& j) {
  const nlohmann::json shape = loss::shape_json(l.shape);
  for (auto it = shape.begin(); it != shape.end(); ++it) j.erase(it.key());
  const std::string preset = loss::matching_preset(shape);
  if (!preset.empty()) {
    j["preset"] = preset;
  } else {
    j.erase("preset");
    j["options"] = shape;
  }
}

}  // namespace

ResolvedExperiment identify(const ExperimentConfig& config) {
  ResolvedExperiment r;
  r.config = config;
  r.canonical = to_json(config, true);
  canonical_loss(config.loss, r.canonical["loss"]);
  // Keys the method never reads do not name a different experiment: a profile's PreSegNet schedule must
  // not send the results of SelfMotion-NG, WeakMotion-NG or raw points to new run ids.
  if (!method_has_presegnet_stage(config.method)) {
    for (const char* k : {"stage1_epochs", "stage1_batch_size", "stage1_samples_per_epoch", "presegnet_bn_train_mode"}) {
      if (r.canonical["train"].erase(k)) r.unread.push_back(std::string("train.") + k);
    }
  }
  r.full = to_json(config, false);
  r.run_id = sha256_hex(r.canonical.dump());
  nlohmann::json group = r.canonical;
  group.erase("seed");
  r.group_id = sha256_hex(group.dump());
  return r;
}

ResolvedExperiment resolve_experiment(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  Node tree = load_config_tree(file);
  for (const auto& o : overrides) apply_override(tree, o, file.string());
  ExperimentConfig config = bind<ExperimentConfig>(tree);
  // The preset supplies the option keys the tree does not set: read the loss section again onto its options.
  config.loss.shape = loss::loss_presets().get(config.loss.preset).options;
  if (const Node* l = tree.find("loss")) bind_into(*l, config.loss);
  return identify(config);
}

namespace {

void emit(std::ostringstream& out, const nlohmann::json& j, int indent) {
  const std::string pad(std::size_t(indent), ' ');
  for (auto it = j.begin(); it != j.end(); ++it) {
    const auto& v = it.value();
    out << pad << it.key() << ":";
    if (v.is_object()) {
      if (v.empty()) {
        out << " {}\n";
      } else {
        out << "\n";
        emit(out, v, indent + 2);
      }
    } else {
      // Scalars and lists of scalars in JSON flow syntax, which YAML reads identically.
      out << " " << v.dump() << "\n";
    }
  }
}

}  // namespace

std::string to_yaml(const nlohmann::json& j) {
  std::ostringstream out;
  emit(out, j, 0);
  return out.str();
}

}  // namespace motionlab::config

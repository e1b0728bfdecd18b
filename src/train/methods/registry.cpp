// The methods by name. A new method: its file in this folder, its factory in methods.hpp, one line here and
// its catalogue entry (name, description, networks) in config/methods.cpp.
#include <map>

#include "config/methods.hpp"
#include "core/error.hpp"
#include "train/methods/methods.hpp"

namespace motionlab::train {

namespace {

std::map<std::string, std::shared_ptr<const Method>>& implementations() {
  static auto* impl = new std::map<std::string, std::shared_ptr<const Method>>{
      {"weakmotion_fb", methods::weakmotion_fb()},   {"weakmotion_cvpr", methods::weakmotion_cvpr()},
      {"weakmotion_ng", methods::weakmotion_ng()},   {"selfmotion_ng", methods::selfmotion_ng()},
      {"raw_points", methods::raw_points()},         {"motionnet", methods::motionnet()},
  };
  return *impl;
}

}  // namespace

const Method& method(const std::string& name) {
  (void)config::method_catalog().get(name);  // InputError listing the valid names
  const auto& impl = implementations();
  auto it = impl.find(name);
  if (it == impl.end()) throw std::logic_error("method '" + name + "' is in the catalogue but has no implementation");
  return *it->second;
}

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const auto& [k, v] : implementations()) names.push_back(k);
  return names;
}

void register_method(const std::string& name, const std::string& description, const config::MethodTraits& traits,
                     std::shared_ptr<const Method> implementation) {
  if (implementations().count(name)) throw std::logic_error("method registry: duplicate name '" + name + "'");
  config::add_method_to_catalog(name, description, traits);
  implementations().emplace(name, std::move(implementation));
}

}  // namespace motionlab::train

// Registries keyed by name (models, losses, penalties, methods, datasets, profiles). A duplicate or
// unknown name throws with the list of valid names; `motionlab list` prints every registry.
#pragma once

#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/strings.hpp"

namespace motionlab {

// Index of all registries, for `motionlab list`.
struct RegistryListing {
  std::string kind;
  std::vector<std::pair<std::string, std::string>> entries;  // name, one-line description
};
void register_listing(const std::string& kind, std::function<RegistryListing()> fn);
std::vector<RegistryListing> all_listings();

template <class Value>
class Registry {
 public:
  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  void add(const std::string& name, std::string description, Value value) {
    std::lock_guard<std::mutex> lock(mu_);
    if (items_.count(name)) throw std::logic_error(kind_ + " registry: duplicate name '" + name + "'");
    items_.emplace(name, Item{std::move(description), std::move(value)});
  }

  const Value& get(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = items_.find(name);
    if (it == items_.end()) {
      std::vector<std::string> names;
      for (const auto& [k, v] : items_) names.push_back(k);
      std::string msg = "unknown " + kind_ + " '" + name + "'";
      if (auto m = closest_match(name, names)) msg += " (did you mean '" + *m + "'?)";
      msg += "; valid: " + join(names, ", ");
      throw InputError(msg);
    }
    return it->second.value;
  }

  bool contains(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mu_);
    return items_.count(name) > 0;
  }

  std::vector<std::string> names() const {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<std::string> out;
    for (const auto& [k, v] : items_) out.push_back(k);
    return out;
  }

  RegistryListing listing() const {
    std::lock_guard<std::mutex> lock(mu_);
    RegistryListing l{kind_, {}};
    for (const auto& [k, v] : items_) l.entries.emplace_back(k, v.description);
    return l;
  }

  const std::string& kind() const { return kind_; }

 private:
  struct Item {
    std::string description;
    Value value;
  };
  std::string kind_;
  mutable std::mutex mu_;
  std::map<std::string, Item> items_;
};

}  // namespace motionlab

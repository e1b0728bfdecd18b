#include "core/registry.hpp"

namespace motionlab {
namespace {
std::mutex& listing_mu() {
  static std::mutex mu;
  return mu;
}
std::vector<std::pair<std::string, std::function<RegistryListing()>>>& listings() {
  static std::vector<std::pair<std::string, std::function<RegistryListing()>>> v;
  return v;
}
}  // namespace

void register_listing(const std::string& kind, std::function<RegistryListing()> fn) {
  std::lock_guard<std::mutex> lock(listing_mu());
  for (const auto& [k, f] : listings())
    if (k == kind) throw std::logic_error("registry listing '" + kind + "' registered twice");
  listings().emplace_back(kind, std::move(fn));
}

std::vector<RegistryListing> all_listings() {
  std::lock_guard<std::mutex> lock(listing_mu());
  std::vector<RegistryListing> out;
  for (const auto& [k, f] : listings()) out.push_back(f());
  return out;
}

}  // namespace motionlab

// Evaluation of a trained motion network by the reference protocol on a split of the cache, with the BEV
// figure data of the sample with the most moving cells and, on request, the protocol's inputs for export.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "eval/export.hpp"
#include "train/method.hpp"

namespace motionlab::train {

// Metrics JSON of `entries` (plus "samples"); `figure` gets the BEV figure data, `exported` every
// sample's arrays (in entry order).
nlohmann::json evaluate(const Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& entries,
                        nlohmann::json* figure = nullptr, eval::ExportArrays* exported = nullptr);

}  // namespace motionlab::train

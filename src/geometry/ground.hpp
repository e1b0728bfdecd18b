// Ground segmenters by name (data.ground.method): the paper's RANSAC and the zone model. Each labels one
// sweep in its own sensor frame; every option is in GroundOptions (and in the data config's hash).
#pragma once

#include <functional>
#include <string>

#include "core/registry.hpp"
#include "geometry/ransac.hpp"

namespace motionlab::geometry {

struct GroundSegmenter {
  std::function<GroundResult(const float* xyz, std::size_t n, const GroundOptions& o, int threads)> run;
};
const Registry<GroundSegmenter>& ground_segmenters();

// The segmenter named by options.method; InputError listing the valid names for an unknown one.
GroundResult segment(const float* xyz, std::size_t n, const GroundOptions& options, int threads);

}  // namespace motionlab::geometry

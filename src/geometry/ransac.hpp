// RANSAC ground segmentation of one sweep in its own sensor frame (the paper's method with the settings of
// the authors' self-supervised code, spec section 7): 3-point planes through low candidate points,
// near-horizontal planes only, most candidate inliers within d_thresh wins; then (beyond [R], which stops
// there) least-squares refits of that plane to its candidate inliers.
#pragma once

#include <cstddef>

#include "geometry/ground_options.hpp"

namespace motionlab::geometry {

GroundResult segment_ground(const float* xyz, std::size_t n, const GroundOptions& options, int threads);

}  // namespace motionlab::geometry

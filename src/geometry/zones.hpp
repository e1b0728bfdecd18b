// A zone-wise ground model beyond the paper (in the spirit of Patchwork, Lim et al. 2021): the paper's
// RANSAC plane as a global prior, then concentric zones of rings and sectors around the sensor, each with
// its own plane fitted from its lowest points and refined on its inliers, accepted only when it is upright,
// close in height to the prior and has enough points; a bin that fails is non-ground, a bin with too few
// points takes the prior plane.
#pragma once

#include "geometry/ransac.hpp"

namespace motionlab::geometry {

GroundResult segment_ground_zones(const float* xyz, std::size_t n, const GroundOptions& options, int threads);

}  // namespace motionlab::geometry

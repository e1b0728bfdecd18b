#include "geometry/ground.hpp"

#include "geometry/zones.hpp"

namespace motionlab::geometry {

const Registry<GroundSegmenter>& ground_segmenters() {
  static const Registry<GroundSegmenter>* reg = [] {
    auto* r = new Registry<GroundSegmenter>("ground");
    r->add("ransac", "the paper's RANSAC: one near-horizontal plane through low candidates (spec section 7)",
           {segment_ground});
    r->add("zones", "zone-wise planes in rings and sectors around the RANSAC prior, upright and near it (Patchwork-like)",
           {segment_ground_zones});
    register_listing("ground", [r] { return r->listing(); });
    return r;
  }();
  return *reg;
}

std::vector<std::string> ground_segmenter_names() { return ground_segmenters().names(); }

GroundResult segment(const float* xyz, std::size_t n, const GroundOptions& options, int threads) {
  return ground_segmenters().get(options.method).run(xyz, n, options, threads);
}

}  // namespace motionlab::geometry

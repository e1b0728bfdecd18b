// RANSAC ground segmentation of one sweep in its own sensor frame (the paper's method with the settings of
// the authors' self-supervised code, spec section 7): 3-point planes through low candidate points,
// near-horizontal planes only, most candidate inliers within d_thresh wins; then (beyond [R], which stops
// there) least-squares refits of that plane to its candidate inliers.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace motionlab::geometry {

struct GroundOptions {
  std::string method = "ransac";  // geometry/ground.hpp: the segmenter
  int iterations = 2000;
  double candidate_max_z = -1.0;  // candidates: z below this (sensor frame, ~1.84 m above the road)
  double distance = 0.4;          // inlier: |n.p + d| < distance (strict)
  double max_angle_deg = 10.0;    // plane normal within this angle of +z or -z
  std::uint64_t seed = 1234;
  // Preprocessing of [R]: close points (|x| < 1 and |y| < 1) are never ground; candidates come from inside the
  // fit box. crop = true also leaves every point outside the box non-ground ([R]'s labelling); false labels
  // every point of the sweep by the plane.
  double close = 1.0;
  std::array<double, 2> x_range{-32, 32}, y_range{-32, 32}, z_range{-3, 2};
  bool crop = false;
  // Least-squares refits of the winning plane to its candidate inliers (each kept while the plane stays
  // near-horizontal). 0 = [R] (no refinement); the paper gives no refinement rule.
  int refit = 3;
  // At most this many candidates (an even stride through them) score the 3-point planes; 0 = all. The
  // refits use every candidate.
  int max_candidates = 0;
  // The zone model (geometry/zones.hpp): per-bin inlier distance (Patchwork's published 0.125 m), seed band above the lowest points, the
  // largest tilt of a bin's plane, its largest height above or below the RANSAC prior, fewest points to fit.
  double zone_distance = 0.125, zone_seed = 0.3, zone_max_tilt_deg = 30.0, zone_max_elevation = 0.6;
  int zone_min_points = 10;
};

struct GroundResult {
  std::vector<std::uint8_t> mask;     // one per input point: 1 = ground
  bool found = false;                 // false: no valid plane, every point is non-ground
  std::array<double, 4> plane{};      // unit normal (a, b, c) with c >= 0, and d: a x + b y + c z + d = 0
  std::int64_t candidates = 0, inliers = 0;  // candidate count, candidate inliers of the best plane
  std::int64_t ground = 0;            // points labelled ground
};

GroundResult segment_ground(const float* xyz, std::size_t n, const GroundOptions& options, int threads);

}  // namespace motionlab::geometry

// RANSAC ground segmentation of one sweep in its own sensor frame (the paper's method with the settings of
// the authors' self-supervised code, spec section 7): 3-point planes through low candidate points,
// near-horizontal planes only, most candidate inliers within d_thresh wins, no refit.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace motionlab::geometry {

struct GroundOptions {
  int iterations = 2000;
  double candidate_max_z = -1.0;  // candidates: z below this (sensor frame, ~1.84 m above the road)
  double distance = 0.4;          // inlier: |n.p + d| < distance (strict)
  double max_angle_deg = 10.0;    // plane normal within this angle of +z or -z
  std::uint64_t seed = 1234;
  // Preprocessing of [R]: close points (|x| < 1 and |y| < 1) and points outside the crop are never ground.
  double close = 1.0;
  std::array<double, 2> x_range{-32, 32}, y_range{-32, 32}, z_range{-3, 2};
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

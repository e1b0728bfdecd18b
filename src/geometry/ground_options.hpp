// The options of the ground segmenters (data.ground.* keys, `motionlab data ground` flags) and their
// result, declared once: `visit` drives the config keys and their checks, the run id, the flags of
// `data ground` and the cache key of `data prepare` (data/prepare.cpp), so a new option is one line here.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config/schema.hpp"

namespace motionlab::geometry {

std::vector<std::string> ground_segmenter_names();  // geometry/ground.cpp: the registered segmenters

struct GroundOptions {
  std::string method = "ransac";  // geometry/ground.hpp: the segmenter
  int iterations = 2000;
  double candidate_max_z = -1.0;  // candidates: z below this (sensor frame, ~1.84 m above the road)
  double distance = 0.4;          // inlier: |n.p + d| < distance (strict)
  double max_angle_deg = 10.0;    // plane normal within this angle of +z or -z
  // Not a config key: `data prepare` seeds each keyframe from its token, `data ground` from --seed.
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
  // At most this many candidates (an even stride through them) score the 3-point planes; 0 = all (the zone
  // model's prior: 8192). The refits use every candidate.
  int max_candidates = 0;
  // The zone model (geometry/zones.hpp): per-bin inlier distance (Patchwork's published 0.125 m), seed band above the lowest points, the
  // largest tilt of a bin's plane, its largest height above or below the RANSAC prior, fewest points to fit.
  double zone_distance = 0.125, zone_seed = 0.3, zone_max_tilt_deg = 30.0, zone_max_elevation = 0.6;
  int zone_min_points = 10;

  // Every key is added_later at its default: a config that leaves data.ground alone keeps the run ids of
  // the results from before the key existed (the cache key keeps them all; data/prepare.cpp).
  template <class V>
  void visit(V& v) {
    using config::Rule;
    v("method", method, Rule().one_of(ground_segmenter_names()).added_later("ransac").doc("ground segmenter (motionlab list ground)"));
    v("distance", distance, Rule().greater_than(0).at_most(10).added_later(0.4).doc("inlier distance to the plane, m"));
    v("iterations", iterations, Rule().between(1, 1000000).added_later(2000).doc("RANSAC iterations"));
    v("candidate_max_z", candidate_max_z, Rule().between(-100, 100).added_later(-1.0).doc("RANSAC candidates lie below this height (sensor frame), m"));
    v("max_angle_deg", max_angle_deg, Rule().between(0, 90).added_later(10.0).doc("largest tilt of the RANSAC plane, degrees"));
    v("refit", refit, Rule().between(0, 100).added_later(3).doc("least-squares refits of the RANSAC plane to its inliers (0 = none)"));
    v("fit_x_range", x_range, Rule().between(-1000, 1000).strictly_increasing().added_later(nlohmann::json::array({-32.0, 32.0})).doc("RANSAC candidates: x box, m"));
    v("fit_y_range", y_range, Rule().between(-1000, 1000).strictly_increasing().added_later(nlohmann::json::array({-32.0, 32.0})).doc("RANSAC candidates: y box, m"));
    v("fit_z_range", z_range, Rule().between(-1000, 1000).strictly_increasing().added_later(nlohmann::json::array({-3.0, 2.0})).doc("RANSAC candidates: z box, m"));
    v("crop", crop, Rule().added_later(false).doc("points outside the fit box are never ground (else every point is labelled)"));
    v("close", close, Rule().between(0, 100).added_later(1.0).doc("points with |x| and |y| below this are never ground (the ego vehicle), m"));
    v("max_candidates", max_candidates, Rule().between(0, 100000000).added_later(0).doc("RANSAC: at most this many candidates score the planes (0 = all)"));
    v("zone_distance", zone_distance, Rule().greater_than(0).at_most(10).added_later(0.125).doc("zones: inlier distance to a bin's plane, m"));
    v("zone_seed", zone_seed, Rule().greater_than(0).at_most(10).added_later(0.3).doc("zones: seed band above a bin's lowest points, m"));
    v("zone_max_tilt_deg", zone_max_tilt_deg, Rule().between(0, 90).added_later(30.0).doc("zones: largest tilt of a bin's plane, degrees"));
    v("zone_max_elevation", zone_max_elevation, Rule().greater_than(0).at_most(100).added_later(0.6).doc("zones: largest height of a bin's plane off the RANSAC prior, m"));
    v("zone_min_points", zone_min_points, Rule().between(3, 1000000).added_later(10).doc("zones: fewest points a bin fits a plane to"));
  }
};

struct GroundResult {
  std::vector<std::uint8_t> mask;     // one per input point: 1 = ground
  bool found = false;                 // false: no valid plane, every point is non-ground
  std::array<double, 4> plane{};      // unit normal (a, b, c) with c >= 0, and d: a x + b y + c z + d = 0
  std::int64_t candidates = 0, inliers = 0;  // candidate count, candidate inliers of the best plane
  std::int64_t ground = 0;            // points labelled ground
};

}  // namespace motionlab::geometry

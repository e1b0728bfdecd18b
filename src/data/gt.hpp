// Ground-truth motion from boxes, MotionNet's protocol reproduced literally (spec section 3): boxes at each
// future sweep (keyframe boxes, or interpolation between the keyframes around the sweep), the inclusive
// inside test with later boxes overwriting the category, the literal rigid transport p' = dR p + (c_n - dR c_0)
// by the point's last containing box that exists at the future sweep (an earlier overlapping box moves the
// point where a later one vanishes), and the per-cell majority rules, validity and 5-class category map.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "data/bev_grid.hpp"

namespace motionlab::data {

// 0 background, 1 vehicle, 2 pedestrian, 3 bicycle, 4 other (prefix match on the category name).
int motion_category(const std::string& category_name);

struct GtBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // normalised
  Eigen::Vector3d size = Eigen::Vector3d::Zero();                // (w, l, h) as nuScenes stores it
};

// Inclusive: |u| <= l/2, |v| <= w/2, |h| <= h/2 in box coordinates.
bool box_contains(const GtBox& box, const Eigen::Vector3d& p);

// Interpolated box at time t between the keyframe boxes (t0, b0) and (t1, b1): t clamped to [t0, t1],
// centre lerp, rotation slerp, size of b1.
GtBox interpolate_box(const GtBox& b0, std::int64_t t0, const GtBox& b1, std::int64_t t1, std::int64_t t);

struct GtInput {
  const float* points = nullptr;  // (N, 3) current sweep in frame r, after close removal and the crop
  std::size_t n = 0;
  std::vector<GtBox> boxes;        // the reference sample's annotations (file order) at sweep r
  std::vector<int> categories;     // motion_category per annotation
  // future[s][a]: box of annotation a at future sweep s + 1 in frame r; nullopt = missing.
  std::vector<std::vector<std::optional<GtBox>>> future;
  bool keep_point_disp = false;  // also return the per-point displacements (tests, diagnostics)
};

struct GtResult {
  std::vector<std::array<std::int16_t, 2>> cells;  // (P) non-empty cells (i, j), sorted by (i, j)
  std::vector<float> disp;                          // (S, P, 2) mean displacement, metres
  std::vector<std::uint8_t> valid;                  // (S, P)
  std::vector<float> category;                      // (P, 5) one-hot or soft histogram
  std::vector<std::uint8_t> point_category;         // (N) per point, 0 = outside every box
  std::vector<std::int16_t> point_instance;         // (N) annotation index, -1 outside
  std::vector<double> point_disp;                   // (S, N, 2) when keep_point_disp; NaN where no containing box exists
  // (cell, step) pairs valid only because an earlier overlapping box moved a point whose own (category)
  // box is missing at that step: where the reference's rule differs from "the last box or NaN".
  std::size_t overlap_kept = 0;
  std::size_t steps() const { return cells.empty() ? 0 : valid.size() / cells.size(); }
  // static <=> |disp_s| <= threshold for every step (empty cells are static)
  bool is_static(std::size_t cell, double threshold = 0.01) const;
};

GtResult compute_gt(const GtInput& in, const BevGrid& grid);

}  // namespace motionlab::data

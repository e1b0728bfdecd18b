// Rigid transforms with the real nuScenes calibration and poses of the fixture info file.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/fs.hpp"
#include "geometry/transform.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::geometry;

namespace {

nlohmann::json info() {
  return nlohmann::json::parse(
      read_file(test::data_path("real/mmdet3d-nuscenes-tests/nus_info.decoded.json")));
}

Eigen::Matrix4d mat(const nlohmann::json& m) {
  Eigen::Matrix4d out;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out(r, c) = m[std::size_t(r)][std::size_t(c)].get<double>();
  return out;
}

double max_abs(const Eigen::Matrix4d& m) { return m.cwiseAbs().maxCoeff(); }

}  // namespace

TEST(Transform, QuaternionsRoundTripTheRealCalibrationAndPoses) {
  const auto j = info();
  for (const auto& s : j["data_list"]) {
    for (const auto* key : {"ego2global"}) {
      const Eigen::Matrix4d m = mat(s[key]);
      const Rigid r = Rigid::from_matrix(m);
      // The stored matrices are float32-rounded rotations: orthonormal to 1e-6.
      EXPECT_LT((r.R * r.R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-6);
      const Rigid back = Rigid::from({r.t.x(), r.t.y(), r.t.z()}, quaternion_of(r.R));
      EXPECT_LT(max_abs(back.matrix() - m), 1e-6);
    }
    const Eigen::Matrix4d l2e = mat(s["lidar_points"]["lidar2ego"]);
    EXPECT_NEAR(l2e(0, 3), 0.9437130093574524, 1e-9);  // LIDAR_TOP sits 1.84 m up, 0.94 m forward
    EXPECT_NEAR(l2e(2, 3), 1.8402299880981445, 1e-9);
    const Rigid lr = Rigid::from_matrix(l2e);
    EXPECT_LT(max_abs(Rigid::from({lr.t.x(), lr.t.y(), lr.t.z()}, quaternion_of(lr.R)).matrix() - l2e), 1e-6);
  }
}

TEST(Transform, SweepChainOnRealPoses) {
  const auto j = info();
  const auto& key = j["data_list"][1];
  const auto& sweep = key["lidar_sweeps"][0];
  const Rigid cs_r = Rigid::from_matrix(mat(key["lidar_points"]["lidar2ego"]));
  const Rigid ego_r = Rigid::from_matrix(mat(key["ego2global"]));
  const Rigid cs_s = Rigid::from_matrix(mat(sweep["lidar_points"]["lidar2ego"]));
  const Rigid ego_s = Rigid::from_matrix(mat(sweep["ego2global"]));
  // The reference sweep maps to itself (to 1e-6: the stored rotations are float32-rounded, so R^T is only
  // nearly their inverse).
  EXPECT_LT(max_abs(sweep_to_reference(cs_r, ego_r, cs_r, ego_r) - Eigen::Matrix4d::Identity()), 1e-6);
  // The chain equals the composition global -> r after s -> global.
  const Eigen::Matrix4d T = sweep_to_reference(cs_s, ego_s, cs_r, ego_r);
  const Eigen::Matrix4d want = ((ego_r * cs_r).inverse() * (ego_s * cs_s)).matrix();
  EXPECT_LT(max_abs(T - want), 1e-6);
  // The ego barely moves between the two stamps (about 2.4 cm per 0.5 s, fixture README): the sweep 0.1 s
  // earlier sits within a few cm and under a degree of the keyframe.
  const double moved = T.block<3, 1>(0, 3).norm();
  EXPECT_LT(moved, 0.05);
  EXPECT_GT(T(0, 0), std::cos(M_PI / 180));
  // Points: float64 arithmetic, float32 result; inverse chains come back.
  const float p[6] = {10.5f, -3.25f, -1.7f, 40.f, 12.f, 0.5f};
  float q[6], back[6];
  transform_points(T, p, 2, q);
  transform_points(Rigid::from_matrix(T).inverse().matrix(), q, 2, back);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(back[i], p[i], 1e-5);
}

TEST(Transform, BoxesMoveLikeTheirCorners) {
  const Rigid cs = Rigid::from({0.94, 0.0, 1.84}, {0.7071, 0.0, 0.0, -0.7071});
  const Rigid ego = Rigid::from({250.0, 917.5, 0.0}, {0.9936, 0.0, 0.0, 0.1130});
  const Box g{{260.0, 920.0, 1.0}, {0.95, 0.0, 0.0, 0.31}};
  const Box r = box_to_reference(g, cs, ego);
  // A corner offset in box coordinates, placed by the global pose, then moved into r, equals the same offset
  // placed by the box's pose in r.
  const Eigen::Vector3d offset(2.0, -0.9, 0.7);
  const Eigen::Vector3d corner_global = rotation_of(g.rotation) * offset + Eigen::Vector3d(260.0, 920.0, 1.0);
  const Eigen::Vector3d via_chain = (ego * cs).inverse().R * corner_global + (ego * cs).inverse().t;
  const Eigen::Vector3d via_box = rotation_of(r.rotation) * offset + Eigen::Vector3d(r.center[0], r.center[1], r.center[2]);
  EXPECT_LT((via_chain - via_box).norm(), 1e-9);
}

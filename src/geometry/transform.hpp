// Rigid transforms of the nuScenes frames (spec section 1): calibrated_sensor (sensor -> ego) and ego_pose
// (ego -> global), quaternions stored (w, x, y, z); the sweep -> reference chain in float64, points rounded
// back to float32 as the reference code does; boxes moved into a reference frame.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstddef>

namespace motionlab::geometry {

using Quat = std::array<double, 4>;  // (w, x, y, z), Hamilton
using Vec3 = std::array<double, 3>;

struct Rigid {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  static Rigid from(const Vec3& translation, const Quat& rotation_wxyz);  // normalises the quaternion
  static Rigid from_matrix(const Eigen::Matrix4d& m);
  Rigid inverse() const;  // [R^T | -R^T t]
  Eigen::Matrix4d matrix() const;
  Rigid operator*(const Rigid& o) const;  // (this o other)(p) = this(other(p))
};

Eigen::Matrix3d rotation_of(const Quat& q_wxyz);
Quat quaternion_of(const Eigen::Matrix3d& R);  // w >= 0

// T_{s->r} = CS_r^-1 EGO_r^-1 EGO_s CS_s, as one 4x4 matrix multiplied left to right in float64.
Eigen::Matrix4d sweep_to_reference(const Rigid& cs_s, const Rigid& ego_s, const Rigid& cs_r, const Rigid& ego_r);

// out = T * [p; 1] per point, in float64, rounded to float32 (in and out may alias).
void transform_points(const Eigen::Matrix4d& T, const float* in, std::size_t n, float* out);

// A box (global centre, rotation) in the reference sensor frame r:
// c' = R_cs^T (R_ego^T (c - t_ego) - t_cs), q' = q_cs^-1 q_ego^-1 q.
struct Box {
  Vec3 center{};
  Quat rotation{1, 0, 0, 0};
};
Box box_to_reference(const Box& global, const Rigid& cs_r, const Rigid& ego_r);

}  // namespace motionlab::geometry

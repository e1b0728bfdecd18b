#include "geometry/transform.hpp"

#include <cmath>

namespace motionlab::geometry {

Eigen::Matrix3d rotation_of(const Quat& q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

Quat quaternion_of(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return {q.w(), q.x(), q.y(), q.z()};
}

Rigid Rigid::from(const Vec3& translation, const Quat& rotation) {
  Rigid r;
  r.R = rotation_of(rotation);
  r.t = Eigen::Vector3d(translation[0], translation[1], translation[2]);
  return r;
}

Rigid Rigid::from_matrix(const Eigen::Matrix4d& m) {
  Rigid r;
  r.R = m.block<3, 3>(0, 0);
  r.t = m.block<3, 1>(0, 3);
  return r;
}

Rigid Rigid::inverse() const {
  Rigid r;
  r.R = R.transpose();
  r.t = -(r.R * t);
  return r;
}

Eigen::Matrix4d Rigid::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = R;
  m.block<3, 1>(0, 3) = t;
  return m;
}

Rigid Rigid::operator*(const Rigid& o) const {
  Rigid r;
  r.R = R * o.R;
  r.t = R * o.t + t;
  return r;
}

Eigen::Matrix4d sweep_to_reference(const Rigid& cs_s, const Rigid& ego_s, const Rigid& cs_r, const Rigid& ego_r) {
  const Eigen::Matrix4d a = cs_r.inverse().matrix() * ego_r.inverse().matrix();
  const Eigen::Matrix4d b = a * ego_s.matrix();
  return b * cs_s.matrix();
}

void transform_points(const Eigen::Matrix4d& T, const float* in, std::size_t n, float* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const double x = in[3 * i], y = in[3 * i + 1], z = in[3 * i + 2];
    const double px = T(0, 0) * x + T(0, 1) * y + T(0, 2) * z + T(0, 3);
    const double py = T(1, 0) * x + T(1, 1) * y + T(1, 2) * z + T(1, 3);
    const double pz = T(2, 0) * x + T(2, 1) * y + T(2, 2) * z + T(2, 3);
    out[3 * i] = float(px);
    out[3 * i + 1] = float(py);
    out[3 * i + 2] = float(pz);
  }
}

Box box_to_reference(const Box& g, const Rigid& cs_r, const Rigid& ego_r) {
  const Eigen::Vector3d c(g.center[0], g.center[1], g.center[2]);
  const Eigen::Vector3d in_ego = ego_r.R.transpose() * (c - ego_r.t);
  const Eigen::Vector3d in_sensor = cs_r.R.transpose() * (in_ego - cs_r.t);
  const Eigen::Quaterniond q(g.rotation[0], g.rotation[1], g.rotation[2], g.rotation[3]);
  const Eigen::Quaterniond qe(ego_r.R), qc(cs_r.R);
  const Eigen::Quaterniond out = (qc.inverse() * qe.inverse() * q.normalized()).normalized();
  return {{in_sensor.x(), in_sensor.y(), in_sensor.z()}, {out.w(), out.x(), out.y(), out.z()}};
}

}  // namespace motionlab::geometry

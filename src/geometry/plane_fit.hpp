// The least-squares plane of a point set, from its mean and scatter matrix: the unit normal is the
// eigenvector of the smallest eigenvalue, turned to +z; d = -n . mean. Shared by RANSAC's refits and the
// zone model's per-bin planes.
#pragma once

#include <Eigen/Dense>

namespace motionlab::geometry {

struct PlaneFit {
  Eigen::Vector3d normal{0, 0, 1};
  double d = 0;
};

inline PlaneFit least_squares_plane(const Eigen::Vector3d& mean, const Eigen::Matrix3d& scatter) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter);
  PlaneFit p;
  p.normal = es.eigenvectors().col(0);  // eigenvalues ascending
  if (p.normal.z() < 0) p.normal = -p.normal;
  p.d = -p.normal.dot(mean);
  return p;
}

}  // namespace motionlab::geometry

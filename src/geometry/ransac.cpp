#include "geometry/ransac.hpp"

#include <cmath>
#include <random>

#include "core/threads.hpp"
#include "geometry/plane_fit.hpp"

namespace motionlab::geometry {

namespace {

struct Plane {
  double a, b, c, d;
  bool valid;
};

// Plane through three points: the normal is the (normalised) cross product, which is the least-singular
// direction of the centred 3-point set; d = -n . centroid.
Plane plane_through(const double* p, const double* q, const double* r, double cos_max) {
  const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
  const double v[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
  double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (len < 1e-9) return {0, 0, 0, 0, false};  // collinear sample
  for (double& x : n) x /= len;
  if (n[2] < 0)
    for (double& x : n) x = -x;
  if (n[2] < cos_max) return {0, 0, 0, 0, false};  // not near-horizontal
  const double cx = (p[0] + q[0] + r[0]) / 3, cy = (p[1] + q[1] + r[1]) / 3, cz = (p[2] + q[2] + r[2]) / 3;
  return {n[0], n[1], n[2], -(n[0] * cx + n[1] * cy + n[2] * cz), true};
}

// Inliers among the candidates (structure of arrays, float64 as the reference); vectorises.
std::int64_t count_inliers(const Plane& pl, const std::vector<double>& x, const std::vector<double>& y,
                           const std::vector<double>& z, double t) {
  std::int64_t count = 0;
  const std::size_t m = x.size();
  for (std::size_t i = 0; i < m; ++i) count += std::abs(pl.a * x[i] + pl.b * y[i] + pl.c * z[i] + pl.d) < t;
  return count;
}

// The least-squares plane of the candidate inliers of `pl`: the normal is the eigenvector of the smallest
// eigenvalue of their covariance. Invalid when fewer than 3 inliers or the plane is not near-horizontal.
Plane refit_plane(const Plane& pl, const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                  double t, double cos_max) {
  auto in = [&](std::size_t i) { return std::abs(pl.a * x[i] + pl.b * y[i] + pl.c * z[i] + pl.d) < t; };
  double m[3] = {0, 0, 0}, c[6] = {0, 0, 0, 0, 0, 0};
  std::int64_t count = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!in(i)) continue;
    m[0] += x[i], m[1] += y[i], m[2] += z[i];
    ++count;
  }
  if (count < 3) return {0, 0, 0, 0, false};
  for (double& v : m) v /= double(count);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!in(i)) continue;
    const double u = x[i] - m[0], v = y[i] - m[1], w = z[i] - m[2];
    c[0] += u * u, c[1] += u * v, c[2] += u * w, c[3] += v * v, c[4] += v * w, c[5] += w * w;
  }
  Eigen::Matrix3d cov;
  cov << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
  const PlaneFit f = least_squares_plane(Eigen::Vector3d(m[0], m[1], m[2]), cov);
  if (f.normal.z() < cos_max) return {0, 0, 0, 0, false};
  return {f.normal.x(), f.normal.y(), f.normal.z(), f.d, true};
}

}  // namespace

GroundResult segment_ground(const float* xyz, std::size_t n, const GroundOptions& o, int threads) {
  GroundResult res;
  res.mask.assign(n, 0);
  std::vector<std::size_t> keep;  // points that may be labelled ground
  std::vector<double> cx, cy, cz;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    if (std::abs(x) < o.close && std::abs(y) < o.close) continue;
    const bool in_box = x > o.x_range[0] && x < o.x_range[1] && y > o.y_range[0] && y < o.y_range[1] &&
                        z > o.z_range[0] && z < o.z_range[1];
    if (!in_box && o.crop) continue;
    keep.push_back(i);
    if (!in_box) continue;
    if (z < o.candidate_max_z) {
      cx.push_back(x);
      cy.push_back(y);
      cz.push_back(z);
    }
  }
  res.candidates = std::int64_t(cx.size());
  if (cx.size() < 3 || o.iterations <= 0) return res;

  // All samples come from one seeded sequence, drawn up front, so that the result does not depend on the
  // thread count; planes are then scored in parallel.
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, cx.size() - 1);
  const double cos_max = std::cos(o.max_angle_deg * M_PI / 180.0);
  std::vector<Plane> planes(std::size_t(o.iterations));
  for (auto& pl : planes) {
    std::size_t s[3];
    s[0] = pick(rng);
    do s[1] = pick(rng); while (s[1] == s[0]);
    do s[2] = pick(rng); while (s[2] == s[0] || s[2] == s[1]);
    double p[3][3];
    for (int k = 0; k < 3; ++k) p[k][0] = cx[s[k]], p[k][1] = cy[s[k]], p[k][2] = cz[s[k]];
    pl = plane_through(p[0], p[1], p[2], cos_max);
  }
  // The scoring set: every candidate, or an even stride through them.
  std::vector<double> sx, sy, sz;
  const bool thin = o.max_candidates > 0 && cx.size() > std::size_t(o.max_candidates);
  if (thin) {
    const double step = double(cx.size()) / double(o.max_candidates);
    for (std::size_t k = 0; k < std::size_t(o.max_candidates); ++k) {
      const auto i = std::size_t(double(k) * step);
      sx.push_back(cx[i]), sy.push_back(cy[i]), sz.push_back(cz[i]);
    }
  }
  const auto& ox = thin ? sx : cx;
  const auto& oy = thin ? sy : cy;
  const auto& oz = thin ? sz : cz;
  std::vector<std::int64_t> score(planes.size(), -1);
  parallel_for(planes.size(), threads, [&](std::size_t i) {
    if (planes[i].valid) score[i] = count_inliers(planes[i], ox, oy, oz, o.distance);
  });
  // The first plane with the most inliers wins (a later one must have strictly more).
  std::int64_t best = -1;
  std::size_t best_i = 0;
  for (std::size_t i = 0; i < planes.size(); ++i)
    if (score[i] > best) best = score[i], best_i = i;
  if (best < 0) return res;  // no valid plane: every point is non-ground (and the static term is dropped)
  if (thin) best = count_inliers(planes[best_i], cx, cy, cz, o.distance);

  Plane pl = planes[best_i];
  for (int round = 0; round < o.refit; ++round) {
    // The least-squares plane of the inliers, whatever its inlier count: the count is what the 3-point planes
    // compete on, and the plane that maximises it rides on the low clutter above the road (on the KITTI scan
    // more RANSAC iterations give more inliers and a lower IoU); the fit to the inliers sits in the ground.
    const Plane next = refit_plane(pl, cx, cy, cz, o.distance, cos_max);
    if (!next.valid) break;
    pl = next, best = count_inliers(next, cx, cy, cz, o.distance);
  }
  res.found = true;
  res.plane = {pl.a, pl.b, pl.c, pl.d};
  res.inliers = best;
  for (std::size_t i : keep) {
    const double x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    if (std::abs(pl.a * x + pl.b * y + pl.c * z + pl.d) < o.distance) {
      res.mask[i] = 1;
      ++res.ground;
    }
  }
  return res;
}

}  // namespace motionlab::geometry

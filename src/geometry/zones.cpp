#include "geometry/zones.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "core/threads.hpp"
#include "geometry/plane_fit.hpp"

namespace motionlab::geometry {

namespace {

// The concentric zone model: ring edges (m) and sectors per zone (Patchwork's KITTI layout).
struct Zone {
  double r0, r1;
  int rings, sectors;
};
constexpr Zone kZones[] = {{2.7, 12.3, 2, 16}, {12.3, 22.0, 4, 32}, {22.0, 41.5, 4, 54}, {41.5, 80.0, 4, 32}};

struct LocalPlane {
  Eigen::Vector3d n{0, 0, 1};
  double d = 0;
  bool valid = false;
};

// PCA plane of the points at idx: the normal is the eigenvector of the smallest covariance eigenvalue.
LocalPlane fit(const float* xyz, const std::vector<std::uint32_t>& idx) {
  LocalPlane p;
  if (idx.size() < 3) return p;
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (auto i : idx) m += Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  m /= double(idx.size());
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (auto i : idx) {
    const Eigen::Vector3d u = Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]) - m;
    c += u * u.transpose();
  }
  const PlaneFit f = least_squares_plane(m, c);
  p.n = f.normal, p.d = f.d, p.valid = true;
  return p;
}

double dist(const LocalPlane& p, const float* q) { return p.n.x() * q[0] + p.n.y() * q[1] + p.n.z() * q[2] + p.d; }

}  // namespace

GroundResult segment_ground_zones(const float* xyz, std::size_t n, const GroundOptions& o, int threads) {
  // The global prior: the paper's RANSAC (with its settings and refits) over the whole sweep.
  // (8192 candidates score its planes: the refits on every candidate place the prior, the zones the rest.)
  GroundOptions prior_options = o;
  if (prior_options.max_candidates <= 0) prior_options.max_candidates = 8192;
  GroundResult res = segment_ground(xyz, n, prior_options, threads);
  if (!res.found) return res;
  LocalPlane prior;
  prior.n = Eigen::Vector3d(res.plane[0], res.plane[1], res.plane[2]);
  prior.d = res.plane[3];
  prior.valid = true;

  // Bins of the zone model (points nearer than the first ring or beyond the last keep the prior's label).
  std::vector<int> first_bin;
  int bins = 0;
  for (const Zone& z : kZones) first_bin.push_back(bins), bins += z.rings * z.sectors;
  std::vector<std::vector<std::uint32_t>> members; members.resize(std::size_t(bins));
  for (std::size_t i = 0; i < n; ++i) {
    const float* q = xyz + 3 * i;
    if (std::abs(q[0]) < o.close && std::abs(q[1]) < o.close) continue;
    if (o.crop && !(q[0] > o.x_range[0] && q[0] < o.x_range[1] && q[1] > o.y_range[0] && q[1] < o.y_range[1] &&
                    q[2] > o.z_range[0] && q[2] < o.z_range[1]))
      continue;
    const double r = std::hypot(double(q[0]), double(q[1]));
    for (std::size_t zi = 0; zi < std::size(kZones); ++zi) {
      const Zone& z = kZones[zi];
      if (r < z.r0 || r >= z.r1) continue;
      const int ring = std::min(z.rings - 1, int((r - z.r0) / (z.r1 - z.r0) * z.rings));
      double a = std::atan2(double(q[1]), double(q[0]));
      if (a < 0) a += 2 * M_PI;
      const int sector = std::min(z.sectors - 1, int(a / (2 * M_PI) * z.sectors));
      members[std::size_t(first_bin[zi] + ring * z.sectors + sector)].push_back(std::uint32_t(i));
      break;
    }
  }
  const double cos_tilt = std::cos(o.zone_max_tilt_deg * M_PI / 180.0);
  std::vector<std::vector<std::uint32_t>> ground(members.size());
  std::vector<char> decided(members.size(), 0);
  parallel_for(members.size(), threads, [&](std::size_t b) {
    const auto& m = members[b];
    if (int(m.size()) < o.zone_min_points) return;  // too few points: the prior decides
    decided[b] = 1;
    // Seeds: the points within zone_seed of the mean height (above the prior) of the lowest ones.
    std::vector<std::pair<double, std::uint32_t>> h;
    h.reserve(m.size());
    for (auto i : m) h.emplace_back(dist(prior, xyz + 3 * i), i);
    const std::size_t low = std::min<std::size_t>(h.size(), 20);
    std::nth_element(h.begin(), h.begin() + std::ptrdiff_t(low - 1), h.end());
    double lpr = 0;
    for (std::size_t k = 0; k < low; ++k) lpr += h[k].first;
    lpr /= double(low);
    std::vector<std::uint32_t> inl;
    for (const auto& [hh, i] : h)
      if (hh < lpr + o.zone_seed) inl.push_back(i);
    LocalPlane p;
    for (int it = 0; it < 3; ++it) {
      p = fit(xyz, inl);
      if (!p.valid) return;
      inl.clear();
      for (auto i : m)
        if (std::abs(dist(p, xyz + 3 * i)) < o.zone_distance) inl.push_back(i);
    }
    // Uprightness and elevation against the prior (at the inliers' centroid).
    if (p.n.z() < cos_tilt || inl.size() < 3) return;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (auto i : inl) c += Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    c /= double(inl.size());
    const double elevation = prior.n.dot(c) + prior.d;
    if (std::abs(elevation) > o.zone_max_elevation) return;
    ground[b] = std::move(inl);
  });
  // Points in decided bins: their zone's verdict; elsewhere the prior plane's (already in res.mask).
  for (std::size_t b = 0; b < members.size(); ++b) {
    if (!decided[b]) continue;
    for (auto i : members[b]) res.mask[i] = 0;
    for (auto i : ground[b]) res.mask[i] = 1;
  }
  res.ground = std::count(res.mask.begin(), res.mask.end(), std::uint8_t(1));
  return res;
}

}  // namespace motionlab::geometry

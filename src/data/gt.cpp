#include "data/gt.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace motionlab::data {

int motion_category(const std::string& name) {
  auto starts = [&](const char* p) { return name.rfind(p, 0) == 0; };
  if (name == "vehicle.car" || name == "vehicle.bus.rigid" || name == "vehicle.bus.bendy") return 1;
  if (starts("human.pedestrian")) return 2;
  if (name == "vehicle.bicycle") return 3;
  return 4;
}

bool box_contains(const GtBox& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = b.rotation.toRotationMatrix().transpose() * (p - b.center);
  return std::abs(q.x()) <= b.size[1] / 2 && std::abs(q.y()) <= b.size[0] / 2 && std::abs(q.z()) <= b.size[2] / 2;
}

GtBox interpolate_box(const GtBox& b0, std::int64_t t0, const GtBox& b1, std::int64_t t1, std::int64_t t) {
  t = std::clamp(t, t0, t1);
  const double a = t1 > t0 ? double(t - t0) / double(t1 - t0) : 1.0;
  GtBox out;
  out.center = b0.center + a * (b1.center - b0.center);
  out.rotation = b0.rotation.slerp(a, b1.rotation).normalized();
  out.size = b1.size;
  return out;
}

bool GtResult::is_static(std::size_t c, double threshold) const {
  const std::size_t P = cells.size(), S = steps();
  for (std::size_t s = 0; s < S; ++s) {
    const float* d = &disp[(s * P + c) * 2];
    if (std::hypot(double(d[0]), double(d[1])) > threshold) return false;
  }
  return true;
}

GtResult compute_gt(const GtInput& in, const BevGrid& grid) {
  GtResult r;
  const std::size_t N = in.n, A = in.boxes.size(), S = in.future.size();
  // Points -> boxes at r: inclusive test, later annotations overwrite earlier ones.
  r.point_category.assign(N, 0);
  r.point_instance.assign(N, -1);
  // Every (point, annotation) containment, in annotation order: the displacement at a future sweep comes
  // from the point's last containing annotation whose box exists there (spec section 3 step 5).
  std::vector<std::pair<std::uint32_t, std::int16_t>> inside;
  for (std::size_t a = 0; a < A; ++a) {
    const GtBox& b = in.boxes[a];
    const Eigen::Matrix3d Rt = b.rotation.toRotationMatrix().transpose();
    const double reach = 0.5 * b.size.norm();
    for (std::size_t i = 0; i < N; ++i) {
      const Eigen::Vector3d p(in.points[3 * i], in.points[3 * i + 1], in.points[3 * i + 2]);
      if ((p - b.center).squaredNorm() > reach * reach) continue;
      const Eigen::Vector3d q = Rt * (p - b.center);
      if (std::abs(q.x()) <= b.size[1] / 2 && std::abs(q.y()) <= b.size[0] / 2 && std::abs(q.z()) <= b.size[2] / 2) {
        r.point_category[i] = std::uint8_t(in.categories[a]);
        r.point_instance[i] = std::int16_t(a);
        inside.emplace_back(std::uint32_t(i), std::int16_t(a));
      }
    }
  }
  // Per point, its containing annotations in increasing order (CSR; a counting sort keeps the order).
  std::vector<std::uint32_t> first(N + 1, 0);
  for (const auto& pa : inside) ++first[pa.first + 1];
  for (std::size_t i = 0; i < N; ++i) first[i + 1] += first[i];
  std::vector<std::int16_t> containing(inside.size());
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (const auto& pa : inside) containing[fill[pa.first]++] = pa.second;
  }
  // Stable sort of the points by cell (i, j).
  std::vector<std::int64_t> key(N);
  for (std::size_t i = 0; i < N; ++i) {
    key[i] = grid.cell_x(in.points[3 * i]) * grid.size_y() + grid.cell_y(in.points[3 * i + 1]);
  }
  std::vector<std::size_t> order(N);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return key[x] < key[y]; });

  // Per-point displacement at each future step (float64), NaN where the box is missing.
  // Rotation of annotation a at step s relative to r: dR = R(q0)^T R(qs) from q0^-1 qs.
  std::vector<Eigen::Matrix3d> dR(S * A);
  std::vector<Eigen::Vector3d> dT(S * A);
  std::vector<char> missing(S * A, 0);
  for (std::size_t s = 0; s < S; ++s) {
    for (std::size_t a = 0; a < A; ++a) {
      const auto& bn = in.future[s][a];
      if (!bn) {
        missing[s * A + a] = 1;
        continue;
      }
      const Eigen::Quaterniond dq = in.boxes[a].rotation.conjugate() * bn->rotation;
      dR[s * A + a] = dq.normalized().toRotationMatrix();
      dT[s * A + a] = bn->center - dR[s * A + a] * in.boxes[a].center;
    }
  }
  // The annotation that moves point i at step s: the last containing one with a box there; -1 when none has.
  auto mover = [&](std::size_t i, std::size_t s) -> int {
    for (std::uint32_t q = first[i + 1]; q > first[i]; --q) {
      const int a = containing[q - 1];
      if (!missing[s * A + std::size_t(a)]) return a;
    }
    return -1;
  };
  if (in.keep_point_disp) {
    r.point_disp.assign(S * N * 2, 0.0);
    for (std::size_t s = 0; s < S; ++s)
      for (std::size_t i = 0; i < N; ++i) {
        if (r.point_instance[i] < 0) continue;
        const int a = mover(i, s);
        double* out = &r.point_disp[(s * N + i) * 2];
        if (a < 0) {
          out[0] = out[1] = std::numeric_limits<double>::quiet_NaN();
          continue;
        }
        const Eigen::Vector3d p(in.points[3 * i], in.points[3 * i + 1], in.points[3 * i + 2]);
        const Eigen::Vector3d d = dR[s * A + std::size_t(a)] * p + dT[s * A + std::size_t(a)] - p;
        out[0] = d.x(), out[1] = d.y();
      }
  }
  for (std::size_t lo = 0; lo < N;) {
    std::size_t hi = lo;
    while (hi < N && key[order[hi]] == key[order[lo]]) ++hi;
    const std::int64_t k = key[order[lo]];
    r.cells.push_back({std::int16_t(k / grid.size_y()), std::int16_t(k % grid.size_y())});
    // Majority category (ties: lower id) and the histogram.
    std::array<int, 5> hist{};
    for (std::size_t q = lo; q < hi; ++q) ++hist[r.point_category[order[q]]];
    int m = 0;
    for (int c = 1; c < 5; ++c)
      if (hist[std::size_t(c)] > hist[std::size_t(m)]) m = c;
    const double count = double(hi - lo);
    const double fm = double(hist[std::size_t(m)]) / count;
    for (int c = 0; c < 5; ++c) {
      r.category.push_back(fm >= 0.8 ? float(c == m) : float(double(hist[std::size_t(c)]) / count));
    }
    for (std::size_t s = 0; s < S; ++s) {
      double sx = 0, sy = 0;
      bool nan = false;
      bool rescued = false;
      if (fm >= 0.5 && m != 0) {
        int used = 0;
        for (std::size_t q = lo; q < hi; ++q) {
          const std::size_t i = order[q];
          if (r.point_category[i] != m) continue;
          const int a = mover(i, s);
          if (a < 0) {
            nan = true;
            break;
          }
          rescued = rescued || a != r.point_instance[i];
          const Eigen::Vector3d p(in.points[3 * i], in.points[3 * i + 1], in.points[3 * i + 2]);
          const Eigen::Vector3d d = dR[s * A + std::size_t(a)] * p + dT[s * A + std::size_t(a)] - p;
          sx += d.x(), sy += d.y();
          ++used;
        }
        if (!nan) sx /= used, sy /= used;
      }
      const bool valid = fm >= 0.5 && !nan;
      if (valid && rescued) ++r.overlap_kept;
      r.disp.push_back(valid ? float(sx) : 0.0f);
      r.disp.push_back(valid ? float(sy) : 0.0f);
      r.valid.push_back(valid ? 1 : 0);
    }
    lo = hi;
  }
  // Reorder (P, S, .) -> (S, P, .).
  const std::size_t P = r.cells.size();
  std::vector<float> disp(S * P * 2);
  std::vector<std::uint8_t> valid(S * P);
  for (std::size_t c = 0; c < P; ++c)
    for (std::size_t s = 0; s < S; ++s) {
      disp[(s * P + c) * 2] = r.disp[(c * S + s) * 2];
      disp[(s * P + c) * 2 + 1] = r.disp[(c * S + s) * 2 + 1];
      valid[s * P + c] = r.valid[c * S + s];
    }
  r.disp = std::move(disp);
  r.valid = std::move(valid);
  return r;
}

}  // namespace motionlab::data

// The parts of a synthetic world (src/data/synth/world.hpp): the seeded random draws, paths, terrain, the
// road network, the ray-traced primitives and the agents' motion along their paths.
#include "data/synth/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace motionlab::data::synth {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double uniform(std::uint64_t& state, double lo, double hi) {
  return lo + (hi - lo) * double(splitmix64(state) >> 11) * (1.0 / 9007199254740992.0);
}

double normal(std::uint64_t& state) {
  // Box-Muller with std:: functions only (identical across runs of one build).
  const double u1 = std::max(uniform(state), 1e-300), u2 = uniform(state);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

// ---------------------------------------------------------------- Path

void Path::finish() {
  cum.assign(points.size(), 0.0);
  for (std::size_t i = 1; i < points.size(); ++i) cum[i] = cum[i - 1] + (points[i] - points[i - 1]).norm();
}

Vec2 Path::at(double s) const {
  if (points.size() == 1) return points[0];
  if (s <= 0) return points.front();
  if (s >= length()) return points.back();
  const auto it = std::upper_bound(cum.begin(), cum.end(), s);
  const std::size_t i = std::size_t(it - cum.begin());
  const double span = cum[i] - cum[i - 1];
  const double a = span > 0 ? (s - cum[i - 1]) / span : 0.0;
  return points[i - 1] + a * (points[i] - points[i - 1]);
}

double Path::heading(double s) const {
  double lo = std::max(0.0, s - 0.5), hi = std::min(length(), s + 0.5);
  if (hi - lo < 1.0) {  // near an end: keep a 1 m chord
    if (lo == 0.0) hi = std::min(length(), 1.0);
    else lo = std::max(0.0, length() - 1.0);
  }
  const Vec2 d = at(hi) - at(lo);
  return std::atan2(d.y(), d.x());
}

Path Path::offset(double d) const {
  Path p;
  p.points.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec2 a = points[i == 0 ? 0 : i - 1], b = points[i + 1 < points.size() ? i + 1 : i];
    Vec2 t = (b - a);
    t /= std::max(t.norm(), 1e-12);
    p.points.push_back(points[i] + d * Vec2(-t.y(), t.x()));
  }
  p.finish();
  return p;
}

Path Path::reversed() const {
  Path p;
  p.points.assign(points.rbegin(), points.rend());
  p.finish();
  return p;
}

// ---------------------------------------------------------------- Terrain

double Terrain::height(double x, double y) const {
  double h = gx * x + gy * y;
  for (const auto& w : waves) h += w.amp * std::sin(w.kx * x + w.px) * std::cos(w.ky * y + w.py);
  return h;
}

Vec2 Terrain::gradient(double x, double y) const {
  Vec2 g(gx, gy);
  for (const auto& w : waves) {
    const double sx = std::sin(w.kx * x + w.px), cx = std::cos(w.kx * x + w.px);
    const double sy = std::sin(w.ky * y + w.py), cy = std::cos(w.ky * y + w.py);
    g.x() += w.amp * w.kx * cx * cy;
    g.y() -= w.amp * w.ky * sx * sy;
  }
  return g;
}

// ---------------------------------------------------------------- RoadNetwork

void RoadNetwork::add(Road road) { roads_.push_back(std::move(road)); }

void RoadNetwork::finish() {
  segments_.clear();
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  for (const auto& r : roads_) {
    for (std::size_t i = 1; i < r.centre.points.size(); ++i) {
      segments_.push_back({r.centre.points[i - 1], r.centre.points[i], r.half_width});
    }
    for (const auto& p : r.centre.points) {
      xmin = std::min(xmin, p.x()), xmax = std::max(xmax, p.x());
      ymin = std::min(ymin, p.y()), ymax = std::max(ymax, p.y());
    }
  }
  // Bins of cell_ metres list every segment within kReach of the cell, so that a query near the roads
  // (where the sign matters) is exact; far away the distance is clipped at kReach (always off-road).
  constexpr double kReach = 30.0;
  x0_ = xmin - kReach, y0_ = ymin - kReach;
  nx_ = int(std::ceil((xmax - xmin + 2 * kReach) / cell_)) + 1;
  ny_ = int(std::ceil((ymax - ymin + 2 * kReach) / cell_)) + 1;
  bins_.assign(std::size_t(nx_) * std::size_t(ny_), {});
  const double pad = kReach + cell_;
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const auto& g = segments_[s];
    const int ix0 = std::max(0, int((std::min(g.a.x(), g.b.x()) - pad - x0_) / cell_));
    const int ix1 = std::min(nx_ - 1, int((std::max(g.a.x(), g.b.x()) + pad - x0_) / cell_));
    const int iy0 = std::max(0, int((std::min(g.a.y(), g.b.y()) - pad - y0_) / cell_));
    const int iy1 = std::min(ny_ - 1, int((std::max(g.a.y(), g.b.y()) + pad - y0_) / cell_));
    for (int ix = ix0; ix <= ix1; ++ix)
      for (int iy = iy0; iy <= iy1; ++iy) bins_[std::size_t(ix) * std::size_t(ny_) + std::size_t(iy)].push_back(int(s));
  }
}

double RoadNetwork::edge_distance(double x, double y) const {
  const int ix = int(std::floor((x - x0_) / cell_)), iy = int(std::floor((y - y0_) / cell_));
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return 30.0;
  double best = 30.0;
  const Vec2 p(x, y);
  for (int s : bins_[std::size_t(ix) * std::size_t(ny_) + std::size_t(iy)]) {
    const auto& g = segments_[std::size_t(s)];
    const Vec2 ab = g.b - g.a;
    const double len2 = ab.squaredNorm();
    const double a = len2 > 0 ? std::clamp((p - g.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (g.a + a * ab)).norm() - g.half_width);
  }
  return best;
}

// ---------------------------------------------------------------- Primitive

double Primitive::bound_radius() const {
  switch (shape) {
    case Shape::kBox: return half.norm();
    case Shape::kCylinder: return std::sqrt(half.x() * half.x() + half.z() * half.z());
    case Shape::kSphere: return half.x();
  }
  return half.norm();
}

double Primitive::intersect(const Vec3& o, const Vec3& d) const {
  const Vec3 rel = o - center;
  switch (shape) {
    case Shape::kSphere: {
      const double r = half.x();
      const double b = rel.dot(d), c = rel.squaredNorm() - r * r;
      const double disc = b * b - c;
      if (disc < 0) return -1;
      const double sq = std::sqrt(disc);
      const double t0 = -b - sq;
      return t0 > 1e-6 ? t0 : -1;  // origin inside: no hit (never the case for the sensor)
    }
    case Shape::kCylinder: {
      const double r = half.x(), hz = half.z();
      double tmin = -1e300, tmax = 1e300;
      // z slab
      if (std::abs(d.z()) < 1e-12) {
        if (std::abs(rel.z()) > hz) return -1;
      } else {
        double t1 = (-hz - rel.z()) / d.z(), t2 = (hz - rel.z()) / d.z();
        if (t1 > t2) std::swap(t1, t2);
        tmin = std::max(tmin, t1), tmax = std::min(tmax, t2);
      }
      const double a = d.x() * d.x() + d.y() * d.y();
      const double b = rel.x() * d.x() + rel.y() * d.y();
      const double c = rel.x() * rel.x() + rel.y() * rel.y() - r * r;
      if (a < 1e-12) {
        if (c > 0) return -1;
      } else {
        const double disc = b * b - a * c;
        if (disc < 0) return -1;
        const double sq = std::sqrt(disc);
        tmin = std::max(tmin, (-b - sq) / a), tmax = std::min(tmax, (-b + sq) / a);
      }
      if (tmin > tmax || tmin <= 1e-6) return -1;
      return tmin;
    }
    case Shape::kBox: {
      const double c = std::cos(yaw), s = std::sin(yaw);
      const Vec3 lo(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y(), rel.z());
      const Vec3 ld(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
      double tmin = -1e300, tmax = 1e300;
      for (int k = 0; k < 3; ++k) {
        if (std::abs(ld[k]) < 1e-12) {
          if (std::abs(lo[k]) > half[k]) return -1;
          continue;
        }
        double t1 = (-half[k] - lo[k]) / ld[k], t2 = (half[k] - lo[k]) / ld[k];
        if (t1 > t2) std::swap(t1, t2);
        tmin = std::max(tmin, t1), tmax = std::min(tmax, t2);
        if (tmin > tmax) return -1;
      }
      return tmin > 1e-6 ? tmin : -1;
    }
  }
  return -1;
}

// ---------------------------------------------------------------- Agent

double Agent::distance_at(double t) const {
  double s;
  if (accel == 0.0) {
    s = s0 + v0 * t;
  } else {
    const double v_lim = accel > 0 ? v_max : v_min;
    const double tc = std::max(0.0, (v_lim - v0) / accel);
    if (t <= tc) s = s0 + v0 * t + 0.5 * accel * t * t;
    else s = s0 + v0 * tc + 0.5 * accel * tc * tc + v_lim * (t - tc);
  }
  return std::clamp(s, 0.0, path.length());
}

}  // namespace motionlab::data::synth

#include "data/synth/lidar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace motionlab::data::synth {

Eigen::Vector3d beam_direction(const LidarSpec& spec, int beam, int step) {
  const double e = (spec.min_elevation_deg +
                    (spec.max_elevation_deg - spec.min_elevation_deg) * beam / std::max(1, spec.beams - 1)) *
                   M_PI / 180.0;
  const double a = 2.0 * M_PI * (step + spec.azimuth_offset) / spec.azimuth_steps;
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

Caster::Caster(const World& world, double t, const SensorPose& sensor, const LidarSpec& spec)
    : world_(world), sensor_(sensor), spec_(spec) {
  world.primitives_at(t, prims_);
  sectors_ = std::max(8, spec.azimuth_steps / 3);
  bins_.assign(std::size_t(sectors_), {});
  const double sector_width = 2.0 * M_PI / sectors_;
  for (std::size_t i = 0; i < prims_.size(); ++i) {
    const Eigen::Vector3d c = sensor.R.transpose() * (prims_[i].center - sensor.t);
    const double r = prims_[i].bound_radius();
    const double dh = std::hypot(c.x(), c.y());
    if (dh - r > spec.max_range) continue;
    const double min_dist = std::max(0.0, dh - r);
    if (dh <= r + 1e-9) {
      for (auto& b : bins_) b.push_back({0.0, int(i)});
      continue;
    }
    const double half = std::asin(std::min(1.0, r / dh)) + 1e-9;
    double az = std::atan2(c.y(), c.x());
    if (az < 0) az += 2 * M_PI;
    const int s0 = int(std::floor((az - half) / sector_width)), s1 = int(std::floor((az + half) / sector_width));
    for (int s = s0; s <= s1; ++s) bins_[std::size_t(((s % sectors_) + sectors_) % sectors_)].push_back({min_dist, int(i)});
  }
  for (auto& b : bins_) std::sort(b.begin(), b.end(), [](const Entry& x, const Entry& y) {
    return x.min_dist < y.min_dist || (x.min_dist == y.min_dist && x.prim < y.prim);
  });
}

double Caster::surface(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double offset) const {
  const Terrain& terrain = world_.terrain();
  double t = (o.z() - terrain.height(o.x(), o.y()) - offset) / -d.z();
  if (!(t > 0) || t > spec_.max_range * 1.5) return -1;
  for (int it = 0; it < 8; ++it) {
    const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
    const double f = o.z() + t * d.z() - terrain.height(x, y) - offset;
    if (std::abs(f) < 1e-7) return t > 0 ? t : -1;
    const Vec2 g = terrain.gradient(x, y);
    const double df = d.z() - g.x() * d.x() - g.y() * d.y();
    if (df > -1e-6) return -1;  // grazing: no reliable crossing
    t -= f / df;
    if (!(t > 0) || t > spec_.max_range * 1.5) return -1;
  }
  const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
  return std::abs(o.z() + t * d.z() - terrain.height(x, y) - offset) < 1e-4 ? t : -1;
}

double Caster::ground(const Eigen::Vector3d& o, const Eigen::Vector3d& d, std::uint8_t* label) const {
  if (d.z() > -1e-4) return -1;
  const RoadNetwork& roads = world_.roads();
  // The raised level (sidewalks, terrain) is reached first along a descending ray; the road level after.
  const double t_hi = surface(o, d, World::kCurbHeight);
  if (t_hi > 0) {
    const Eigen::Vector3d q = o + t_hi * d;
    if (roads.edge_distance(q.x(), q.y()) >= 0) {
      *label = world_.ground_label(q.x(), q.y());
      return t_hi;
    }
  }
  const double t_lo = surface(o, d, 0.0);
  if (t_lo > 0) {
    const Eigen::Vector3d q = o + t_lo * d;
    if (roads.edge_distance(q.x(), q.y()) < 0) {
      *label = cls::kDriveable;
      return t_lo;
    }
  }
  if (t_hi > 0 && t_lo > 0) {  // over the road at curb height, off it at road height: the curb face
    double a = t_hi, b = t_lo;
    for (int it = 0; it < 20; ++it) {
      const double m = 0.5 * (a + b);
      const Eigen::Vector3d q = o + m * d;
      (roads.edge_distance(q.x(), q.y()) < 0 ? a : b) = m;
    }
    *label = cls::kSidewalk;
    return b;
  }
  return -1;
}

Hit Caster::cast(const Eigen::Vector3d& d) const {
  Hit hit;
  const Eigen::Vector3d& o = sensor_.t;
  std::uint8_t glabel = 0;
  double best = ground(o, d, &glabel);
  if (best > 0) hit.label = glabel;
  else best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d ds = sensor_.R.transpose() * d;
  double az = std::atan2(ds.y(), ds.x());
  if (az < 0) az += 2 * M_PI;
  const int sector = std::min(sectors_ - 1, int(az / (2.0 * M_PI / sectors_)));
  for (const Entry& e : bins_[std::size_t(sector)]) {
    if (e.min_dist > best) break;  // horizontal distance bounds the range from below
    const Primitive& p = prims_[std::size_t(e.prim)];
    const double t = p.intersect(o, d);
    if (t > 0 && t < best) {
      best = t;
      hit.label = p.label;
      hit.agent = p.agent;
    }
  }
  if (best <= spec_.max_range) hit.range = best;
  else hit.label = 0, hit.agent = -1;
  return hit;
}

Hit Caster::cast_brute_force(const Eigen::Vector3d& d) const {
  Hit hit;
  std::uint8_t glabel = 0;
  double best = ground(sensor_.t, d, &glabel);
  if (best > 0) hit.label = glabel;
  else best = std::numeric_limits<double>::infinity();
  for (const Primitive& p : prims_) {
    const double t = p.intersect(sensor_.t, d);
    if (t > 0 && t < best) best = t, hit.label = p.label, hit.agent = p.agent;
  }
  if (best <= spec_.max_range) hit.range = best;
  else hit.label = 0, hit.agent = -1;
  return hit;
}

RayReturn simulate_ray(const Caster& caster, const LidarSpec& spec, const Eigen::Vector3d& ds, std::uint64_t& rng) {
  Hit hit = caster.cast(caster.sensor().R * ds);
  const double u_drop = uniform(rng), noise = normal(rng), u_int = uniform(rng);
  RayReturn out;
  out.u_intensity = u_int;
  // The roof is nearer than anything in the world (agents never enter the ego's box).
  bool roof = false;
  if (spec.ego_roof && ds.z() < 0) {
    const double t_roof = spec.roof_drop / -ds.z();
    if (std::abs(t_roof * ds.x()) < spec.roof_half_x && std::abs(t_roof * ds.y()) < spec.roof_half_y) {
      hit.range = t_roof, hit.label = cls::kEgo, hit.agent = -1, roof = true;
    }
  }
  const double frac = hit.range / spec.max_range;
  if (hit.range < 0 || (!roof && u_drop < spec.dropout + 0.1 * frac * frac)) return out;  // no return
  out.range = std::max(0.05, hit.range + spec.range_noise * noise);
  const float refl = roof                             ? 8.0f
                     : hit.agent >= 0                 ? 40.0f
                     : hit.label == cls::kVegetation ? 10.0f
                     : hit.label == cls::kManmade    ? 30.0f
                                                      : 6.0f;
  out.intensity = std::round(float(refl * (0.5 + u_int)));
  out.label = hit.label;
  out.agent = hit.agent;
  return out;
}

Sweep simulate_sweep(const World& world, double t, const SensorPose& sensor, const LidarSpec& spec, std::uint64_t seed) {
  const Caster caster(world, t, sensor, spec);
  Sweep out;
  out.points.reserve(std::size_t(spec.beams * spec.azimuth_steps) * 5);
  std::uint64_t rng = seed;
  for (int a = 0; a < spec.azimuth_steps; ++a) {
    for (int b = 0; b < spec.beams; ++b) {
      const Eigen::Vector3d ds = beam_direction(spec, b, a);
      const RayReturn ret = simulate_ray(caster, spec, ds, rng);
      if (ret.range < 0) {
        if (!spec.no_return_points) continue;
        // No return: a point on the ray's azimuth in the sensor's horizontal plane, 0.05-0.95 m out.
        const double h = std::max(1e-9, std::hypot(ds.x(), ds.y())), r0 = 0.05 + 0.9 * ret.u_intensity;
        out.points.push_back(float(r0 * ds.x() / h));
        out.points.push_back(float(r0 * ds.y() / h));
        out.points.push_back(0.0f);
        out.points.push_back(0.0f);
        out.points.push_back(float(b));
        out.labels.push_back(cls::kEgo);
        out.agents.push_back(-1);
        continue;
      }
      const double r = ret.range;
      out.points.push_back(float(r * ds.x()));
      out.points.push_back(float(r * ds.y()));
      out.points.push_back(float(r * ds.z()));
      out.points.push_back(ret.intensity);
      out.points.push_back(float(b));
      out.labels.push_back(ret.label);
      out.agents.push_back(ret.agent);
    }
  }
  return out;
}

}  // namespace motionlab::data::synth

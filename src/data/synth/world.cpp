#include "data/synth/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace motionlab::data::synth {

// ---------------------------------------------------------------- World

namespace {

Path straight(const Vec2& from, double heading, double length, double step = 2.0) {
  Path p;
  const int n = std::max(1, int(std::ceil(length / step)));
  for (int i = 0; i <= n; ++i) p.points.push_back(from + (length * i / n) * Vec2(std::cos(heading), std::sin(heading)));
  p.finish();
  return p;
}

struct AgentKind {
  const char* category;
  std::uint8_t label;
};

}  // namespace

World::World(std::uint64_t seed, const SceneOptions& options) : options_(options) {
  std::uint64_t rng = seed * 0x2545F4914F6CDD1Dull + 0x1234567ull;
  terrain_.gx = uniform(rng, -0.02, 0.02);
  terrain_.gy = uniform(rng, -0.02, 0.02);
  for (int k = 0; k < 2; ++k) {
    Terrain::Wave w{};
    w.amp = uniform(rng, 0.05, 0.2);
    w.kx = 2 * M_PI / uniform(rng, 30, 90);
    w.ky = 2 * M_PI / uniform(rng, 30, 90);
    w.px = uniform(rng, 0, 2 * M_PI);
    w.py = uniform(rng, 0, 2 * M_PI);
    terrain_.waves.push_back(w);
  }
  build_roads(rng);
  build_ego(rng);
  build_structure(rng);
  build_agents(rng);
  prune_collisions();
}

namespace {

// 2-D oriented rectangles (centre, yaw, half length, half width) overlap test by separating axes.
bool rects_overlap(const Vec2& ca, double ya, double la, double wa, const Vec2& cb, double yb, double lb, double wb) {
  const Vec2 ax[4] = {{std::cos(ya), std::sin(ya)}, {-std::sin(ya), std::cos(ya)}, {std::cos(yb), std::sin(yb)},
                      {-std::sin(yb), std::cos(yb)}};
  const Vec2 d = cb - ca;
  for (const Vec2& n : ax) {
    const double ra = la * std::abs(n.dot(ax[0])) + wa * std::abs(n.dot(ax[1]));
    const double rb = lb * std::abs(n.dot(ax[2])) + wb * std::abs(n.dot(ax[3]));
    if (std::abs(d.dot(n)) > ra + rb) return false;
  }
  return true;
}

}  // namespace

void World::prune_collisions() {
  // Agents never share space with each other or with the ego vehicle: an agent whose box (plus a 0.3 m
  // margin) overlaps an earlier kept agent or the ego at any instant is dropped (static ones come first).
  constexpr double kMargin = 0.3, kStep = 0.1;
  const int steps = int(std::ceil(options_.duration_s / kStep)) + 1;
  std::vector<Agent> kept;
  std::vector<std::vector<AgentPose>> kept_poses;
  std::vector<std::pair<Vec2, double>> ego(static_cast<std::size_t>(steps));
  for (int k = 0; k < steps; ++k) {
    const EgoPose e = ego_pose(k * kStep);
    const Vec2 fwd = e.rotation.col(0).head<2>().normalized();
    ego[std::size_t(k)] = {e.translation.head<2>() + 1.3 * fwd, std::atan2(fwd.y(), fwd.x())};
  }
  std::vector<Agent> all = std::move(agents_);
  agents_.clear();
  for (auto& a : all) {
    agents_.push_back(a);
    std::vector<AgentPose> poses(static_cast<std::size_t>(steps));
    for (int k = 0; k < steps; ++k) poses[std::size_t(k)] = agent_pose(agents_.size() - 1, k * kStep);
    agents_.pop_back();
    const double la = a.size.y() / 2 + kMargin, wa = a.size.x() / 2 + kMargin;
    bool clash = false;
    for (int k = 0; k < steps && !clash; ++k) {
      const AgentPose& p = poses[std::size_t(k)];
      const Vec2 c = p.center.head<2>();
      clash = rects_overlap(c, p.yaw, la, wa, ego[std::size_t(k)].first, ego[std::size_t(k)].second, 2.4, 1.0);
      for (std::size_t j = 0; j < kept.size() && !clash; ++j) {
        const AgentPose& q = kept_poses[j][std::size_t(k)];
        if ((q.center.head<2>() - c).squaredNorm() > 400.0) continue;
        clash = rects_overlap(c, p.yaw, la, wa, q.center.head<2>(), q.yaw, kept[j].size.y() / 2, kept[j].size.x() / 2);
      }
    }
    if (!clash) {
      kept.push_back(std::move(a));
      kept_poses.push_back(std::move(poses));
    }
  }
  agents_ = std::move(kept);
}

void World::build_roads(std::uint64_t& rng) {
  // The main road: straight pieces and arcs, long enough for the ego's drive with 150 m on either side.
  Path centre;
  double heading = uniform(rng, -M_PI, M_PI);
  Vec2 p = Vec2(uniform(rng, -50, 50), uniform(rng, -50, 50)) - 150.0 * Vec2(std::cos(heading), std::sin(heading));
  centre.points.push_back(p);
  const double need = 150.0 + options_.duration_s * 15.0 + 200.0;
  double length = 0;
  bool first = true;
  while (length < need) {
    const bool arc = !first && uniform(rng) < 0.5;
    if (!arc) {
      // The piece the ego starts on is straight and long: it carries the intersection when there is one.
      const double len = first ? 200.0 : uniform(rng, 40, 90);
      const int n = int(std::ceil(len / 2.0));
      for (int i = 1; i <= n; ++i) centre.points.push_back(p + (len * i / n) * Vec2(std::cos(heading), std::sin(heading)));
      p = centre.points.back();
      length += len;
    } else {
      const double radius = uniform(rng, 60, 220), sweep = uniform(rng, 15, 40) * M_PI / 180 * (uniform(rng) < 0.5 ? -1 : 1);
      const double len = radius * std::abs(sweep);
      const int n = int(std::ceil(len / 2.0));
      for (int i = 1; i <= n; ++i) {
        heading += sweep / n;
        p += (len / n) * Vec2(std::cos(heading), std::sin(heading));
        centre.points.push_back(p);
      }
      length += len;
    }
    first = false;
  }
  centre.finish();
  const double hw = uniform(rng) < 0.5 ? 8.0 : 6.0;
  roads_.add({centre, hw});
  ego_s0_ = 150.0;
  main_lane_ = centre.offset(-1.75);
  if (uniform(rng) < 0.7) {
    has_intersection_ = true;
    const double s_i = ego_s0_ + uniform(rng, 15, 45);
    intersection_ = centre.at(s_i);
    intersection_heading_ = centre.heading(s_i);
    const double h = intersection_heading_ + M_PI / 2;
    roads_.add({straight(intersection_ - 120.0 * Vec2(std::cos(h), std::sin(h)), h, 240.0), 6.0});
  }
  roads_.finish();
}

void World::build_ego(std::uint64_t& rng) {
  // Speed knots every 2.5 s; a knot is a stop with probability 0.2, so the ego sometimes halts.
  const int knots = int(std::ceil(options_.duration_s / 2.5)) + 2;
  std::vector<double> v(static_cast<std::size_t>(knots));
  for (auto& k : v) k = uniform(rng) < 0.2 ? 0.0 : uniform(rng, 3.0, 13.0);
  const std::size_t n = std::size_t(std::ceil(options_.duration_s / kEgoDt)) + 2;
  ego_s_.assign(n, ego_s0_);
  auto speed = [&](double t) {
    const double u = t / 2.5;
    const std::size_t i = std::min(std::size_t(u), v.size() - 2);
    const double a = std::clamp(u - double(i), 0.0, 1.0);
    return v[i] + a * (v[i + 1] - v[i]);
  };
  for (std::size_t i = 1; i < n; ++i) {
    const double t = double(i) * kEgoDt;
    ego_s_[i] = ego_s_[i - 1] + 0.5 * kEgoDt * (speed(t - kEgoDt) + speed(t));
  }
}

EgoPose World::ego_pose(double t) const {
  const double u = std::clamp(t / kEgoDt, 0.0, double(ego_s_.size() - 1));
  const std::size_t i = std::min(std::size_t(u), ego_s_.size() - 2);
  const double s = ego_s_[i] + (u - double(i)) * (ego_s_[i + 1] - ego_s_[i]);
  const Vec2 p = main_lane_.at(s);
  const double h = main_lane_.heading(s);
  const Vec2 g = terrain_.gradient(p.x(), p.y());
  const Vec3 up = Vec3(-g.x(), -g.y(), 1.0).normalized();
  Vec3 fwd(std::cos(h), std::sin(h), 0.0);
  fwd = (fwd - fwd.dot(up) * up).normalized();
  EgoPose e;
  e.translation = Vec3(p.x(), p.y(), terrain_.height(p.x(), p.y()));
  e.rotation.col(0) = fwd;
  e.rotation.col(1) = up.cross(fwd);
  e.rotation.col(2) = up;
  return e;
}

std::uint8_t World::ground_label(double x, double y) const {
  const double d = roads_.edge_distance(x, y);
  if (d < 0) return cls::kDriveable;
  return d < kSidewalkWidth ? cls::kSidewalk : cls::kTerrain;
}

double World::ground_height(double x, double y) const {
  return terrain_.height(x, y) + (roads_.edge_distance(x, y) < 0 ? 0.0 : kCurbHeight);
}

void World::build_structure(std::uint64_t& rng) {
  auto add_box = [&](const Vec2& c, double yaw, double l, double w, double z0, double h, std::uint8_t label, float refl) {
    Primitive b;
    b.shape = Primitive::Shape::kBox;
    b.center = Vec3(c.x(), c.y(), z0 + h / 2);
    b.half = Vec3(l / 2, w / 2, h / 2);
    b.yaw = yaw;
    b.label = label;
    b.reflectivity = refl;
    structure_.push_back(b);
  };
  auto footprint_clear = [&](const Vec2& c, double yaw, double l, double w, double clearance) {
    const Vec2 ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
    for (double u : {-0.5, 0.0, 0.5})
      for (double v : {-0.5, 0.0, 0.5}) {
        const Vec2 q = c + u * l * ax + v * w * ay;
        if (roads_.edge_distance(q.x(), q.y()) < clearance) return false;
      }
    return true;
  };
  auto add_tree = [&](const Vec2& c) {
    const double base = ground_height(c.x(), c.y());
    const double trunk = uniform(rng, 2.0, 3.5);
    Primitive t;
    t.shape = Primitive::Shape::kCylinder;
    t.half = Vec3(uniform(rng, 0.12, 0.3), 0, trunk / 2);
    t.half.y() = t.half.x();
    t.center = Vec3(c.x(), c.y(), base + trunk / 2);
    t.label = cls::kVegetation;
    t.reflectivity = 12;
    structure_.push_back(t);
    const int blobs = int(uniform(rng, 5, 10));
    for (int k = 0; k < blobs; ++k) {
      Primitive s;
      s.shape = Primitive::Shape::kSphere;
      s.half = Vec3::Constant(uniform(rng, 0.6, 1.6));
      s.center = Vec3(c.x() + uniform(rng, -1.3, 1.3), c.y() + uniform(rng, -1.3, 1.3),
                      base + trunk + uniform(rng, 0.4, 2.2));
      s.label = cls::kVegetation;
      s.reflectivity = 10;
      structure_.push_back(s);
    }
  };
  auto add_bush = [&](const Vec2& c) {
    const double base = ground_height(c.x(), c.y());
    const int blobs = int(uniform(rng, 3, 7));
    for (int k = 0; k < blobs; ++k) {
      Primitive s;
      s.shape = Primitive::Shape::kSphere;
      const double r = uniform(rng, 0.3, 0.7);
      s.half = Vec3::Constant(r);
      s.center = Vec3(c.x() + uniform(rng, -1.0, 1.0), c.y() + uniform(rng, -1.0, 1.0), base + r * 0.8);
      s.label = cls::kVegetation;
      s.reflectivity = 9;
      structure_.push_back(s);
    }
  };

  for (const auto& road : roads_.roads()) {
    const Path& c = road.centre;
    const double hw = road.half_width;
    for (int side : {-1, 1}) {
      // Frontage: buildings and walls set back behind the sidewalk, with gaps.
      double s = uniform(rng, 0, 10);
      while (s < c.length() - 10) {
        const double len = uniform(rng, 8, 30);
        const double mid = s + len / 2;
        const double yaw = c.heading(mid);
        const Vec2 n(-std::sin(yaw), std::cos(yaw));
        if (uniform(rng) < options_.building_density) {
          if (uniform(rng) < 0.25) {  // a wall right behind the sidewalk
            const double off = hw + kSidewalkWidth + uniform(rng, 0.5, 2.0);
            const Vec2 ctr = c.at(mid) + side * off * n;
            if (footprint_clear(ctr, yaw, len, 0.3, kSidewalkWidth))
              add_box(ctr, yaw, len, 0.3, ground_height(ctr.x(), ctr.y()) - 0.2, uniform(rng, 1.5, 3.0) + 0.2,
                      cls::kManmade, 30);
          } else {
            const double depth = uniform(rng, 8, 15), setback = uniform(rng, 1.0, 7.0);
            const double off = hw + kSidewalkWidth + setback + depth / 2;
            const Vec2 ctr = c.at(mid) + side * off * n;
            if (footprint_clear(ctr, yaw, len, depth, kSidewalkWidth))
              add_box(ctr, yaw, len, depth, ground_height(ctr.x(), ctr.y()) - 0.5, uniform(rng, 4.0, 18.0) + 0.5,
                      cls::kManmade, 35);
            // Bushes in the setback strip.
            if (setback > 2.5 && uniform(rng) < 0.6 * options_.vegetation_density) {
              const Vec2 b = c.at(mid + uniform(rng, -len / 3, len / 3)) + side * (hw + kSidewalkWidth + setback / 2) * n;
              if (roads_.edge_distance(b.x(), b.y()) > kSidewalkWidth + 0.5) add_bush(b);
            }
          }
        }
        s += len + uniform(rng, 2, 12);
      }
      // Trees and poles on the sidewalk.
      for (double t = uniform(rng, 0, 15); t < c.length(); t += uniform(rng, 8, 22)) {
        const double yaw = c.heading(t);
        const Vec2 n(-std::sin(yaw), std::cos(yaw));
        if (uniform(rng) < 0.55 * options_.vegetation_density) {
          const Vec2 q = c.at(t) + side * (hw + kSidewalkWidth - 0.8) * n;
          if (roads_.edge_distance(q.x(), q.y()) > 1.5) add_tree(q);
        }
      }
      for (double t = uniform(rng, 0, 30); t < c.length(); t += uniform(rng, 20, 40)) {
        const double yaw = c.heading(t);
        const Vec2 n(-std::sin(yaw), std::cos(yaw));
        const Vec2 q = c.at(t) + side * (hw + 0.4) * n;
        if (roads_.edge_distance(q.x(), q.y()) < 0.2) continue;
        Primitive pole;
        pole.shape = Primitive::Shape::kCylinder;
        const double h = uniform(rng, 4.0, 8.0);
        pole.half = Vec3(0.12, 0.12, h / 2);
        pole.center = Vec3(q.x(), q.y(), ground_height(q.x(), q.y()) + h / 2);
        pole.label = cls::kManmade;
        pole.reflectivity = 40;
        structure_.push_back(pole);
      }
    }
  }
}

void World::build_agents(std::uint64_t& rng) {
  const Path& centre = roads_.roads()[0].centre;
  const double hw = roads_.roads()[0].half_width;
  const double span_lo = ego_s0_ - 70, span_hi = ego_s0_ + options_.duration_s * 10.0 + 90;

  auto make = [&](const char* category, std::uint8_t label, double l, double w, double h) {
    Agent a;
    a.category = category;
    a.label = label;
    a.size = Vec3(w, l, h);
    // Geometry 0.1 m inside the annotated box, as annotators draw boxes slightly loose.
    const double gl = l - 0.2, gw = w - 0.2, gh = h - 0.1;
    if (label == cls::kCar) {
      a.parts.push_back({Vec3(0, 0, (0.3 + 0.6 * gh) / 2), Vec3(gl / 2, gw / 2, (0.6 * gh - 0.3) / 2)});
      a.parts.push_back({Vec3(-0.05 * gl, 0, (0.6 * gh + gh) / 2), Vec3(0.28 * gl, gw / 2 - 0.08, 0.2 * gh)});
    } else if (label == cls::kTruck) {
      a.parts.push_back({Vec3(gl / 2 - 1.1, 0, (0.4 + 0.85 * gh) / 2), Vec3(1.0, gw / 2, (0.85 * gh - 0.4) / 2)});
      a.parts.push_back({Vec3(-1.1, 0, (0.5 + gh) / 2), Vec3(gl / 2 - 1.1, gw / 2, (gh - 0.5) / 2)});
    } else if (label == cls::kBus) {
      a.parts.push_back({Vec3(0, 0, (0.35 + gh) / 2), Vec3(gl / 2, gw / 2, (gh - 0.35) / 2)});
    } else if (label == cls::kBicycle) {
      a.parts.push_back({Vec3(0, 0, 0.5), Vec3(gl / 2, 0.06, 0.4)});
      a.parts.push_back({Vec3(-0.1, 0, (0.8 + gh) / 2), Vec3(0.22, 0.18, (gh - 0.8) / 2)});
    } else if (label == cls::kPedestrian) {
      a.parts.push_back({Vec3(0, 0, 0.45), Vec3(0.12, 0.16, 0.45)});
      a.parts.push_back({Vec3(0, 0, (0.9 + gh - 0.22) / 2), Vec3(0.15, 0.22, (gh - 0.22 - 0.9) / 2)});
      a.parts.push_back({Vec3(0, 0, gh - 0.11), Vec3(0.1, 0.1, 0.11)});
    } else {
      a.parts.push_back({Vec3(0, 0, gh / 2), Vec3(gl / 2, gw / 2, gh / 2)});
    }
    return a;
  };
  auto vehicle = [&](std::uint64_t& r) {
    const double u = uniform(r);
    if (u < 0.7) return make("vehicle.car", cls::kCar, uniform(r, 3.9, 4.9), uniform(r, 1.75, 2.0), uniform(r, 1.45, 1.75));
    if (u < 0.85) return make("vehicle.truck", cls::kTruck, uniform(r, 6.0, 9.0), uniform(r, 2.3, 2.5), uniform(r, 2.8, 3.4));
    return make("vehicle.bus.rigid", cls::kBus, uniform(r, 10.0, 12.0), 2.55, uniform(r, 3.0, 3.3));
  };
  auto set_motion = [&](Agent& a, double v0, double v_max) {
    a.v0 = v0, a.v_min = 0, a.v_max = std::max(v_max, v0);
    if (v0 > 0 && uniform(rng) < 0.35) a.accel = uniform(rng, -2.0, 1.5);
  };
  auto lane_path = [&](double offset, bool forward) {
    const Path p = centre.offset(offset);
    return forward ? p : p.reversed();
  };
  std::vector<double> forward_lanes{-1.75}, lanes_against{1.75};
  if (hw >= 8) forward_lanes.push_back(-5.25), lanes_against.push_back(5.25);

  // Parked vehicles along both curbs (static foreground), clear of the intersection.
  for (int k = 0; k < options_.parked_vehicles; ++k) {
    Agent a = vehicle(rng);
    const int side = uniform(rng) < 0.5 ? -1 : 1;
    const double s = uniform(rng, span_lo, span_hi);
    if (has_intersection_ && (centre.at(s) - intersection_).norm() < 14) continue;
    a.path = lane_path(side * (hw - 0.5 - a.size.x() / 2), side < 0);
    a.s0 = side < 0 ? s : a.path.length() - s;
    agents_.push_back(std::move(a));
  }
  // Moving vehicles in the lanes other than the ego's: slow and fast, some accelerating or braking.
  for (int k = 0; k < options_.moving_vehicles; ++k) {
    Agent a = vehicle(rng);
    const bool forward = forward_lanes.size() > 1 && uniform(rng) < 0.35;
    const auto& lanes = forward ? forward_lanes : lanes_against;
    const double off = forward ? forward_lanes[1] : lanes[std::size_t(uniform(rng) * double(lanes.size())) % lanes.size()];
    a.path = lane_path(off, forward);
    const double s = uniform(rng, span_lo, span_hi);
    a.s0 = forward ? s : a.path.length() - s;
    const double v = uniform(rng) < 0.25 ? uniform(rng, 0.5, 5.0) : uniform(rng, 5.0, 17.0);
    set_motion(a, v, uniform(rng, v, 18.0));
    agents_.push_back(std::move(a));
  }
  // At the intersection: right turns from the main road and traffic across it.
  if (has_intersection_) {
    const double c = std::cos(intersection_heading_), s = std::sin(intersection_heading_);
    auto local = [&](double x, double y) -> Vec2 { return intersection_ + Vec2(c * x - s * y, s * x + c * y); };
    for (int k = 0; k < 2; ++k) {
      Agent a = make("vehicle.car", cls::kCar, uniform(rng, 3.9, 4.7), 1.85, 1.55);
      const double r = 7.0;
      for (double x = -90; x < -1.75 - r; x += 2) a.path.points.push_back(local(x, -1.75));
      for (int i = 0; i <= 12; ++i) {
        const double th = M_PI / 2 * (1 - i / 12.0);
        a.path.points.push_back(local(-1.75 - r + r * std::cos(th), -1.75 - r + r * std::sin(th)));
      }
      for (double y = -1.75 - r - 2; y > -90; y -= 2) a.path.points.push_back(local(-1.75, y));
      a.path.finish();
      a.s0 = uniform(rng, 40, 95);
      set_motion(a, uniform(rng, 3.0, 7.0), 9.0);
      agents_.push_back(std::move(a));
    }
    const Path& cross = roads_.roads()[1].centre;
    for (int k = 0; k < 3; ++k) {
      Agent a = vehicle(rng);
      const bool fwd = uniform(rng) < 0.5;
      a.path = fwd ? cross.offset(-1.75) : cross.offset(-1.75).reversed();
      a.s0 = uniform(rng, 40, 160);
      const double v = uniform(rng, 4.0, 14.0);
      set_motion(a, v, v + 3);
      agents_.push_back(std::move(a));
    }
  }
  // Cyclists at the right edge of the lanes.
  for (int k = 0; k < options_.cyclists; ++k) {
    Agent a = make("vehicle.bicycle", cls::kBicycle, 1.75, 0.65, 1.75);
    const bool forward = uniform(rng) < 0.5;
    a.path = lane_path(forward ? -3.2 : 3.2, forward);
    const double s = uniform(rng, span_lo, span_hi);
    a.s0 = forward ? s : a.path.length() - s;
    set_motion(a, uniform(rng, 2.5, 7.0), 8.0);
    agents_.push_back(std::move(a));
  }
  // Pedestrians: walking or standing on the sidewalks, and some crossing the road.
  for (int k = 0; k < options_.pedestrians; ++k) {
    Agent a = make("human.pedestrian.adult", cls::kPedestrian, uniform(rng, 0.6, 0.8), uniform(rng, 0.6, 0.75),
                   uniform(rng, 1.6, 1.85));
    const double s = uniform(rng, span_lo, span_hi);
    if (uniform(rng) < 0.2) {
      const Vec2 q = centre.at(s);
      const double h = centre.heading(s) + (uniform(rng) < 0.5 ? 1 : -1) * M_PI / 2;
      a.path = straight(q - (hw + 2.0) * Vec2(std::cos(h), std::sin(h)), h, 2 * (hw + 2.0), 0.5);
      a.s0 = uniform(rng, -4.0, 2.0);
      a.s0 = std::max(0.0, a.s0);
      set_motion(a, uniform(rng, 1.0, 1.6), 1.8);
    } else {
      const int side = uniform(rng) < 0.5 ? -1 : 1;
      const bool forward = uniform(rng) < 0.5;
      a.path = lane_path(side * (hw + uniform(rng, 0.8, 2.4)), forward);
      a.s0 = forward ? s : a.path.length() - s;
      if (uniform(rng) < 0.7) set_motion(a, uniform(rng, 0.8, 1.8), 2.0);
    }
    agents_.push_back(std::move(a));
  }
  // Traffic cones and barriers at the curb (static foreground of the "other" category).
  for (int k = 0; k < options_.cones; ++k) {
    const bool barrier = uniform(rng) < 0.4;
    Agent a = barrier ? make("movable_object.barrier", cls::kBarrier, 2.0, 0.5, 1.0)
                      : make("movable_object.trafficcone", cls::kCone, 0.45, 0.45, 0.9);
    const int side = uniform(rng) < 0.5 ? -1 : 1;
    a.path = lane_path(side * (hw - 0.4), true);
    a.s0 = uniform(rng, span_lo, span_hi);
    agents_.push_back(std::move(a));
  }
}

AgentPose World::agent_pose(std::size_t i, double t) const {
  const Agent& a = agents_[i];
  const double s = a.distance_at(t);
  const Vec2 p = a.path.at(s);
  AgentPose pose;
  pose.yaw = a.path.heading(s);
  pose.center = Vec3(p.x(), p.y(), ground_height(p.x(), p.y()) + a.size.z() / 2);
  return pose;
}

void World::primitives_at(double t, std::vector<Primitive>& out) const {
  out = structure_;
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    const Agent& a = agents_[i];
    const AgentPose pose = agent_pose(i, t);
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    const double ground = pose.center.z() - a.size.z() / 2;
    for (const Part& part : a.parts) {
      Primitive b;
      b.shape = Primitive::Shape::kBox;
      b.center = Vec3(pose.center.x() + c * part.offset.x() - s * part.offset.y(),
                      pose.center.y() + s * part.offset.x() + c * part.offset.y(), ground + part.offset.z());
      b.half = part.half;
      b.yaw = pose.yaw;
      b.label = a.label;
      b.agent = std::int32_t(i);
      b.reflectivity = a.label == cls::kPedestrian ? 15 : 45;
      out.push_back(b);
    }
  }
}

}  // namespace motionlab::data::synth

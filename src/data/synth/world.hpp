// A procedural driving world: terrain (gentle slope and undulation), a road network (straight and curved
// roads, an intersection), curbs and raised sidewalks, buildings, walls, vegetation, poles, and agents
// (parked and moving cars, trucks, buses, cyclists, pedestrians, cones) whose poses are exact functions of
// time. The LiDAR (lidar.hpp) casts rays against it; the nuScenes writer (writer.hpp) records it.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

namespace motionlab::data::synth {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// nuScenes-lidarseg class indices used by the generator (spec section 4 table).
namespace cls {
constexpr std::uint8_t kNoise = 0, kPedestrian = 2, kBarrier = 9, kCone = 12, kBicycle = 14, kBus = 16, kCar = 17,
                       kTruck = 23, kDriveable = 24, kSidewalk = 26, kTerrain = 27, kManmade = 28, kStaticOther = 29,
                       kVegetation = 30, kEgo = 31;
}

// A polyline parametrised by arc length.
struct Path {
  std::vector<Vec2> points;
  std::vector<double> cum;  // arc length at each point
  void finish();            // computes cum
  double length() const { return cum.empty() ? 0.0 : cum.back(); }
  Vec2 at(double s) const;       // clamped to [0, length]
  double heading(double s) const;  // direction of travel (radians), from a 1 m chord
  Path offset(double d) const;   // parallel path, d > 0 to the left
  Path reversed() const;
};

struct Terrain {
  double gx = 0, gy = 0;  // base slope
  struct Wave {
    double amp, kx, ky, px, py;
  };
  std::vector<Wave> waves;
  double height(double x, double y) const;
  Vec2 gradient(double x, double y) const;
};

// Roads as centre lines with half widths; the area within a half width is driveable surface, the band
// beyond is raised by the curb height (sidewalk, then terrain).
class RoadNetwork {
 public:
  struct Road {
    Path centre;
    double half_width;
  };
  void add(Road road);
  void finish();  // builds the segment bins
  // Signed distance to the nearest road edge: < 0 on a road, >= 0 off the roads.
  double edge_distance(double x, double y) const;
  const std::vector<Road>& roads() const { return roads_; }

 private:
  struct Segment {
    Vec2 a, b;
    double half_width;
  };
  std::vector<Road> roads_;
  std::vector<Segment> segments_;
  double x0_ = 0, y0_ = 0, cell_ = 10.0;
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<int>> bins_;
};

// Solid primitives. Boxes rotate about z only.
struct Primitive {
  enum class Shape : std::uint8_t { kBox, kCylinder, kSphere } shape = Shape::kBox;
  Vec3 center{0, 0, 0};
  Vec3 half{0.5, 0.5, 0.5};  // box: half extents along (heading, left, up); cylinder: (r, r, half height); sphere: r
  double yaw = 0;
  std::uint8_t label = 0;
  std::int32_t agent = -1;  // index of the agent it belongs to, -1 for static structure
  float reflectivity = 20;
  double bound_radius() const;
  // Ray o + t d (|d| = 1): smallest t > 0 of entry, or a negative value for a miss.
  double intersect(const Vec3& o, const Vec3& d) const;
};

// An agent part in the agent's frame (x forward, y left, z up from the ground).
struct Part {
  Vec3 offset;
  Vec3 half;
};

struct Agent {
  std::string category;  // nuScenes category name, e.g. vehicle.car
  std::uint8_t label = 0;
  Vec3 size{0, 0, 0};  // annotated box (w, l, h) as nuScenes stores it
  std::vector<Part> parts;
  Path path;
  double s0 = 0, v0 = 0, accel = 0, v_min = 0, v_max = 0;
  // Position along the path at time t (seconds from the scene start).
  double distance_at(double t) const;
};

// An agent's box in the global frame at one instant.
struct AgentPose {
  Vec3 center;  // box centre (z = ground height + h / 2)
  double yaw;
};

struct EgoPose {
  Vec3 translation;  // ego frame origin (on the ground, under the rear axle)
  Eigen::Matrix3d rotation;  // ego -> global; x forward, y left, z up (the terrain normal)
};

struct SceneOptions {
  double duration_s = 8.0;
  int moving_vehicles = 8, parked_vehicles = 6, cyclists = 3, pedestrians = 10, cones = 4;
  double building_density = 1.0;  // 0..1, fraction of road frontage with buildings or walls
  double vegetation_density = 1.0;
};

class World {
 public:
  // The scene of `seed` (scenes of one dataset use different seeds).
  World(std::uint64_t seed, const SceneOptions& options);

  const Terrain& terrain() const { return terrain_; }
  const RoadNetwork& roads() const { return roads_; }
  const std::vector<Primitive>& structure() const { return structure_; }
  const std::vector<Agent>& agents() const { return agents_; }
  double duration() const { return options_.duration_s; }

  EgoPose ego_pose(double t) const;
  AgentPose agent_pose(std::size_t agent, double t) const;
  // Every primitive at time t: static structure, agents' parts and the ego vehicle's body.
  void primitives_at(double t, std::vector<Primitive>& out) const;
  // Ground label and height of a surface point (x, y): driveable, sidewalk (raised curb) or terrain.
  std::uint8_t ground_label(double x, double y) const;
  double ground_height(double x, double y) const;  // terrain plus the curb where off-road

  static constexpr double kCurbHeight = 0.15;
  static constexpr double kSidewalkWidth = 3.0;

 private:
  void build_roads(std::uint64_t& rng);
  void build_structure(std::uint64_t& rng);
  void build_agents(std::uint64_t& rng);
  void build_ego(std::uint64_t& rng);
  void prune_collisions();

  SceneOptions options_;
  Terrain terrain_;
  RoadNetwork roads_;
  Path main_lane_;  // the ego's lane
  std::vector<double> ego_s_;  // ego arc length every kEgoDt
  static constexpr double kEgoDt = 0.01;
  std::vector<Primitive> structure_;
  std::vector<Agent> agents_;
  std::vector<Path> crossing_paths_;
  double ego_s0_ = 0;
  bool has_intersection_ = false;
  Vec2 intersection_{0, 0};
  double intersection_heading_ = 0;  // heading of the main road there
};

// SplitMix64 helpers for deterministic, platform-independent randomness.
std::uint64_t splitmix64(std::uint64_t& state);
double uniform(std::uint64_t& state, double lo = 0.0, double hi = 1.0);
double normal(std::uint64_t& state);

}  // namespace motionlab::data::synth

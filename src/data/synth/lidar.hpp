// A rotating 32-beam LiDAR like nuScenes' HDL-32E, ray cast against the synthetic world: the first hit
// along each ray (occlusion is exact), range noise, range-dependent dropout, intensity and ring index.
// Primitives are binned by azimuth sector and sorted by distance, so a ray tests few of them.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "data/synth/world.hpp"

namespace motionlab::data::synth {

struct LidarSpec {
  int beams = 32;
  double min_elevation_deg = -30.67, max_elevation_deg = 10.67;
  int azimuth_steps = 1080;
  // The azimuth of step k is (k + azimuth_offset) steps: half a step keeps every ray off the sensor's axes,
  // where a point's cell would depend on rounding (|x| or |y| about 1e-16 after the pose transform).
  double azimuth_offset = 0.5;
  double max_range = 70.0;
  double range_noise = 0.012;  // metres (1 sigma)
  double dropout = 0.02;       // base probability of a lost return; grows with range
  // What the real LIDAR_TOP records besides the world: the ego vehicle's roof under the sensor (a
  // rectangle roof_drop below it, roof_half_x across and roof_half_y along the car, sensor frame) returns
  // points on the lower beams, and a ray without a return (a miss or a dropout) is still written, as a
  // point at z = 0 within 1 m of the sensor, as nuScenes does (32 x 1084 points in every real sweep). Both
  // are labelled vehicle.ego and fall inside the close-point square that every pipeline removes.
  bool ego_roof = true;
  double roof_drop = 0.35, roof_half_x = 0.5, roof_half_y = 0.8;
  bool no_return_points = true;
};

// Sensor pose in the global frame: p_global = R p_sensor + t. Sensor frame: x right, y forward, z up.
struct SensorPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

struct Hit {
  double range = -1;  // metres along the unit ray; < 0: nothing within range
  std::uint8_t label = 0;
  std::int32_t agent = -1;
};

// The world frozen at one instant, seen from one sensor position.
class Caster {
 public:
  Caster(const World& world, double t, const SensorPose& sensor, const LidarSpec& spec);
  // First hit along the global unit direction d from the sensor (no noise, no dropout).
  Hit cast(const Eigen::Vector3d& d_global) const;
  // The same without the sector bins: every primitive is tested (the oracle of the tests).
  Hit cast_brute_force(const Eigen::Vector3d& d_global) const;
  const SensorPose& sensor() const { return sensor_; }

 private:
  double ground(const Eigen::Vector3d& o, const Eigen::Vector3d& d, std::uint8_t* label) const;
  double surface(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double offset) const;

  const World& world_;
  SensorPose sensor_;
  LidarSpec spec_;
  std::vector<Primitive> prims_;
  int sectors_;
  struct Entry {
    double min_dist;
    int prim;
  };
  std::vector<std::vector<Entry>> bins_;
};

struct Sweep {
  std::vector<float> points;          // n x 5: x, y, z, intensity, ring (sensor frame)
  std::vector<std::uint8_t> labels;   // nuScenes-lidarseg class per point
  std::vector<std::int32_t> agents;   // agent index per point, -1 for structure and ground
  std::size_t size() const { return labels.size(); }
};

// One ray of a turn, noise and dropout drawn from `rng` (3 draws per ray, returned or not): the range
// (< 0: no return), intensity, class and agent. `ds` is the unit ray in the sensor frame.
struct RayReturn {
  double range = -1;
  float intensity = 0;
  std::uint8_t label = 0;
  std::int32_t agent = -1;
  double u_intensity = 0;  // the third draw (the no-return points of simulate_sweep use it)
};
RayReturn simulate_ray(const Caster& caster, const LidarSpec& spec, const Eigen::Vector3d& ds, std::uint64_t& rng);

// One full turn at time t (all rays at the same instant: no rolling-shutter distortion). World hits carry
// their class and agent; roof and no-return points are labelled cls::kEgo with agent -1.
Sweep simulate_sweep(const World& world, double t, const SensorPose& sensor, const LidarSpec& spec, std::uint64_t seed);

// The unit ray of (beam, azimuth step) in the sensor frame.
Eigen::Vector3d beam_direction(const LidarSpec& spec, int beam, int step);

}  // namespace motionlab::data::synth

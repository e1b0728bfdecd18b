// `motionlab data ground`: RANSAC ground segmentation of one sweep (more `data` commands come with the
// dataset reader and the synthetic generator).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "cli/cli.hpp"
#include "core/npy.hpp"
#include "core/threads.hpp"
#include "data/pointcloud.hpp"
#include "geometry/ransac.hpp"

namespace motionlab::cli {

struct DataGroundOptions {
  std::string points, out;
  geometry::GroundOptions ransac;
  int threads = 0;
};

int run_data_ground(const DataGroundOptions& opt) {
  const data::PointCloud cloud = data::read_pcd_bin(opt.points);
  const auto r =
      geometry::segment_ground(cloud.xyz.data(), cloud.size(), opt.ransac, ThreadBudget::resolve(opt.threads).total);
  NpyArray mask = NpyArray::zeros(DType::kUInt8, {std::int64_t(cloud.size())});
  std::copy(r.mask.begin(), r.mask.end(), mask.data.begin());
  write_npy(opt.out, mask);
  char plane[160];
  std::snprintf(plane, sizeof plane, "%.4f x + %.4f y + %.4f z + %.4f = 0", r.plane[0], r.plane[1], r.plane[2],
                r.plane[3]);
  std::cout << opt.points << ": " << cloud.size() << " points, " << r.candidates << " candidates (z < "
            << opt.ransac.candidate_max_z << " m)\n";
  if (r.found) {
    std::cout << "plane: " << plane << " (tilt " << std::acos(r.plane[2]) * 180.0 / M_PI << " deg, height "
              << r.plane[3] << " m below the sensor), " << r.inliers << " candidate inliers\n";
  } else {
    std::cout << "no near-horizontal plane found: every point is non-ground\n";
  }
  std::cout << "ground: " << r.ground << " points (" << 100.0 * double(r.ground) / double(cloud.size())
            << "%) -> " << opt.out << "\n";
  return 0;
}

void add_data_command(CLI::App& app, Action& action) {
  auto* d = app.add_subcommand("data", "Datasets: ground segmentation (reader, synth and prepare to come)");
  d->require_subcommand(1);
  auto o = std::make_shared<DataGroundOptions>();
  auto* g = d->add_subcommand("ground", "RANSAC ground of one sweep in its own sensor frame: uint8 per point, 1 = ground");
  g->add_option("--points", o->points, "A .pcd.bin sweep (x, y, z, intensity, ring float32)")->required();
  g->add_option("--out", o->out, "MASK.npy to write")->required();
  g->add_option("--iterations", o->ransac.iterations, "RANSAC iterations")->capture_default_str()->check(CLI::Range(1, 1000000));
  g->add_option("--distance", o->ransac.distance, "Inlier distance to the plane (m)")->capture_default_str()->check(CLI::Range(0.001, 10.0));
  g->add_option("--candidate-max-z", o->ransac.candidate_max_z, "Candidates lie below this height (m)")->capture_default_str();
  g->add_option("--max-angle", o->ransac.max_angle_deg, "Max tilt of the plane (degrees)")->capture_default_str()->check(CLI::Range(0.0, 90.0));
  g->add_option("--seed", o->ransac.seed, "RNG seed")->capture_default_str();
  g->add_option("--threads", o->threads, "Threads (0 = the budget)")->capture_default_str();
  g->callback([&action, o] { action = [o] { return run_data_ground(*o); }; });
}

}  // namespace motionlab::cli

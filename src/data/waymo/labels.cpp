#include "data/waymo/labels.hpp"

namespace motionlab::data::waymo {

GtBox gt_box(const Box& b) {
  GtBox g;
  g.center = Eigen::Vector3d(b.center_x, b.center_y, b.center_z);
  g.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(b.heading, Eigen::Vector3d::UnitZ()));
  g.size = Eigen::Vector3d(b.width, b.length, b.height);
  return g;
}

int motion_category(int label_type) {
  switch (label_type) {
    case kVehicle: return 1;
    case kPedestrian: return 2;
    case kCyclist: return 3;
    case kSign: return 4;
    default: return 0;
  }
}

BevGrid waymo_grid() {
  BevGrid g;
  g.x_range = {-32.0, 32.0};
  g.y_range = {-32.0, 32.0};
  g.z_range = {-1.0, 4.0};
  g.voxel = {0.25, 0.25, 0.4};
  return g;
}

}  // namespace motionlab::data::waymo

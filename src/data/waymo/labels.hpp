// Waymo laser labels as motionlab's boxes and motion categories (spec: Waymo §4-5): the box is size
// (width, length, height) rotated by heading about +z; Vehicle 1, Pedestrian 2, Cyclist 3, Sign 4 (BG,
// "others"), Unknown 0.
#pragma once

#include "data/gt.hpp"
#include "data/waymo/frame.hpp"

namespace motionlab::data::waymo {

GtBox gt_box(const Box& box);

// The motion category of a Label.Type: VEHICLE 1, PEDESTRIAN 2, CYCLIST 3, SIGN 4, anything else 0.
int motion_category(int label_type);

// The BEV grid of the paper's Waymo setting: [-32, 32]^2 x [-1, 4] m, voxel 0.25 x 0.25 x 0.4 (256 x 256 x 13).
BevGrid waymo_grid();

}  // namespace motionlab::data::waymo

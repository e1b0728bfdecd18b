// BEV voxelisation with the reference's exact rule (strict crop, float64 index arithmetic on float32
// coordinates) and binary occupancy, laid out (H = x cells, W = y cells, C = height bins).
#pragma once

#include <cstdint>
#include <vector>

#include "data/bev_grid.hpp"

namespace motionlab::data {

// Occupancy (H * W * C, row-major over x, y, z), 1 where at least one point falls in the voxel.
std::vector<std::uint8_t> voxelize(const float* xyz, std::size_t n, const BevGrid& grid);

// Cells (H * W) holding at least one in-range point: the non_empty_map of the loss and the evaluation.
std::vector<std::uint8_t> non_empty_cells(const float* xyz, std::size_t n, const BevGrid& grid);

}  // namespace motionlab::data

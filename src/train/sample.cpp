#include "train/sample.hpp"

#include <torch/torch.h>

#include "data/bev.hpp"
#include "train/context.hpp"

namespace motionlab::train {

DenseGt dense_gt(const data::SampleGt& gt, std::int64_t H, std::int64_t W) {
  DenseGt d;
  const std::size_t P = gt.cell_count(), HW = std::size_t(H * W);
  d.steps = gt.steps;
  d.disp.assign(std::size_t(d.steps) * HW * 2, 0.0f);
  d.valid.assign(std::size_t(d.steps) * HW, 0.0f);
  d.category.assign(HW * 5, 0.0f);
  d.non_empty.assign(HW, 0.0f);
  for (std::size_t p = 0; p < P; ++p) {
    const std::size_t cell = std::size_t(gt.cells[2 * p]) * std::size_t(W) + std::size_t(gt.cells[2 * p + 1]);
    d.non_empty[cell] = 1.0f;
    for (int q = 0; q < 5; ++q) d.category[cell * 5 + std::size_t(q)] = gt.category[p * 5 + std::size_t(q)];
    for (int st = 0; st < d.steps; ++st) {
      const std::size_t s = std::size_t(st);
      d.disp[(s * HW + cell) * 2] = gt.disp[(s * P + p) * 2];
      d.disp[(s * HW + cell) * 2 + 1] = gt.disp[(s * P + p) * 2 + 1];
      d.valid[s * HW + cell] = float(gt.valid[s * P + p]);
    }
  }
  return d;
}

Sample load_sample(const Context& c, const data::CacheEntry& e, bool with_gt) {
  const auto f = data::CacheFile::open(e.file, c.hash, true);
  Sample s;
  s.entry = e;
  data::SampleParts parts;
  parts.gt_motion = with_gt;
  s.record = data::read_sample(f, parts);
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y(), C = c.grid.size_z();
  const auto& counts = s.record.voxel_counts;
  const auto T = std::int64_t(counts.size());
  s.bev = torch::zeros({T, H, W, C}, torch::kFloat32);
  float* b = s.bev.data_ptr<float>();
  const auto& vox = s.record.voxels;
  std::size_t v = 0;
  for (std::int64_t t = 0; t < T; ++t)
    for (std::int32_t k = 0; k < counts[std::size_t(t)]; ++k, ++v) {
      const std::int64_t i = vox[3 * v], j = vox[3 * v + 1], z = vox[3 * v + 2];
      b[((t * H + i) * W + j) * C + z] = 1.0f;
    }
  if (with_gt) s.gt = dense_gt(s.record.gt, H, W);
  return s;
}

torch::Tensor occupancy_tensor(const std::vector<float>& xyz, const data::BevGrid& grid) {
  const auto occ = data::voxelize(xyz.data(), xyz.size() / 3, grid);
  auto bev = torch::empty({1, grid.size_x(), grid.size_y(), grid.size_z()}, torch::kFloat32);
  float* p = bev.data_ptr<float>();
  for (std::size_t i = 0; i < occ.size(); ++i) p[i] = float(occ[i]);
  return bev;
}

torch::Tensor non_empty_tensor(const data::SampleGt& gt, std::int64_t H, std::int64_t W) {
  auto ne = torch::zeros({H, W}, torch::kFloat32);
  float* p = ne.data_ptr<float>();
  for (std::size_t q = 0; q + 1 < gt.cells.size(); q += 2) p[std::int64_t(gt.cells[q]) * W + gt.cells[q + 1]] = 1.0f;
  return ne;
}

}  // namespace motionlab::train

// The Chamfer family of motion losses as composable options (penalty, past term, confidence reweighting,
// smoothness, static term, combination rule), named presets for the paper's ablation rows, and the
// forward computation on nanoflann neighbours (only matched pairs enter autograd).
#pragma once

#include <torch/types.h>

#include <map>
#include <string>
#include <vector>

#include "core/config/schema.hpp"
#include "core/registry.hpp"
#include "data/bev_grid.hpp"
#include "config/loss_options.hpp"
#include "loss/penalty.hpp"

namespace motionlab::loss {

// One training sample's point sets, all in the current frame, float32 (N, 3).
struct MotionLossSample {
  torch::Tensor past, current, future;  // FG (FB) or non-ground (NG) points; may be empty
  torch::Tensor current_all;            // every in-range FG/NG point of the current frame (cell masks);
                                        // undefined = `current`
  torch::Tensor static_points;          // BG (FB) or ground (NG) points of the current frame; may be undefined
  torch::Tensor non_empty;              // (H, W) occupancy; needed by the cvpr_ccd combination
};

struct LossResult {
  torch::Tensor total;                   // scalar with autograd history (zero without grad when all skipped)
  std::map<std::string, double> terms;   // batch values of each term; `motion_length` (not a term of the total):
                                         // the mean length (m) of the 0.5 s motion of the supervised current
                                         // points, 0 for a network that predicts no motion
  int skipped_samples = 0;               // samples whose Chamfer terms were skipped (an empty frame)
  // With term_graphs: each term's batch value as a tensor with autograd history (chamfer_future,
  // chamfer_past, smooth, static), for a caller that differentiates one term alone (the Python module).
  std::map<std::string, torch::Tensor> term_tensors;
};

// disp: (B, 2, H, W) predicted 0.5 s BEV displacement (channel 0 along x/H, 1 along y/W).
// epoch: 1-based, decides whether the confidence weights apply (epoch > conf_warmup_epochs) and which
// penalty (L1 while epoch <= penalty_warmup_epochs).
// Where the nearest neighbours are found: kd_tree (nanoflann on the host, float64 distances), dense (exact
// brute force on disp's device, float32 distances: nn_dense.hpp), auto (dense when disp is on a GPU, else
// the KD-tree). The two agree but where two candidates' distances tie in float32 (tests/unit/test_loss).
enum class NeighbourSearch { kAuto, kKdTree, kDense };

// The point sets of `batch` are host tensors; the loss is computed on disp's device.
LossResult motion_loss(const torch::Tensor& disp, const std::vector<MotionLossSample>& batch,
                       const MotionLossOptions& options, const data::BevGrid& grid, int epoch, int threads,
                       NeighbourSearch search = NeighbourSearch::kAuto, bool term_graphs = false);

// Per-point motion (N, 3) from the BEV field of one sample (2, H, W): the 2-D motion of each point's cell,
// vertical motion zero ([P] eq. BEV_to_point).
torch::Tensor point_motion(const torch::Tensor& disp_sample, const torch::Tensor& points, const data::BevGrid& grid);
// Checks a (B, 2, H, W) prediction against the batch size and the grid, and that it is finite;
// InputError "<what>: ..." otherwise.
void check_bev_prediction(const torch::Tensor& t, std::size_t batch, const data::BevGrid& grid, const std::string& what);
// Flat cell index i * W + j of each point (int64, N).
torch::Tensor cell_index(const torch::Tensor& points, const data::BevGrid& grid);


}  // namespace motionlab::loss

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
#include "loss/penalty.hpp"

namespace motionlab::loss {

struct MotionLossOptions {
  PenaltyOptions penalty;
  bool past_term = true;          // L_SR(P0 - F0, P-1) besides the future term
  bool reweight = true;           // multi-frame consistency weights w0, w+-1 ([P] eqs. 4-8)
  double theta2 = 0.5;            // w0 = exp(-||yf + yb||^2 / (2 theta^2)); [P] theta^2 = 0.5 -> 1 m^2
  int conf_warmup_epochs = 10;    // weights apply from epoch warmup + 1 on (1-based epochs) ([C])
  double smooth_weight = 1.0;     // weight of L_smooth (0 = off)
  int smooth_k = 8;               // neighbours per point (excluding itself)
  double smooth_radius = 0.0;     // > 0: only neighbours within this radius (metres), at most smooth_k
  double static_weight = 0.005;   // phi: weight of the static term on BG / ground points
  std::string combination = "paper";  // "paper": plain sum ([P]); "cvpr_ccd": [C]'s cell-count weighting

  template <class V>
  void visit(V& v) {
    using config::Rule;
    v("penalty", penalty);
    v("past_term", past_term, Rule().doc("add the backward (past) Chamfer term"));
    v("reweight", reweight, Rule().doc("confidence reweighting from multi-frame consistency"));
    v("theta2", theta2, Rule().greater_than(0).at_most(1e6).doc("theta^2 of the Gaussian confidence (m^2)"));
    v("conf_warmup_epochs", conf_warmup_epochs, Rule().between(0, 100000).doc("epochs before reweighting starts"));
    v("smooth_weight", smooth_weight, Rule().at_least(0).at_most(1e6).doc("weight of the smoothness term"));
    v("smooth_k", smooth_k, Rule().between(1, 64).doc("neighbours of the smoothness term"));
    v("smooth_radius", smooth_radius, Rule().at_least(0).at_most(100).doc("radius neighbourhood (0 = kNN only)"));
    v("static_weight", static_weight, Rule().at_least(0).at_most(1e6).doc("phi: static-term weight"));
    v("combination", combination,
      Rule().one_of({"paper", "cvpr_ccd"}).doc("paper: plain sum; cvpr_ccd: the public CCD exactly"));
  }
};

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
  std::map<std::string, double> terms;   // batch values of each term
  int skipped_samples = 0;               // samples whose Chamfer terms were skipped (an empty frame)
};

// disp: (B, 2, H, W) predicted 0.5 s BEV displacement (channel 0 along x/H, 1 along y/W).
// epoch: 1-based, decides whether the confidence weights apply.
LossResult motion_loss(const torch::Tensor& disp, const std::vector<MotionLossSample>& batch,
                       const MotionLossOptions& options, const data::BevGrid& grid, int epoch, int threads);

// Per-point motion (N, 3) from the BEV field of one sample (2, H, W): the 2-D motion of each point's cell,
// vertical motion zero ([P] eq. BEV_to_point).
torch::Tensor point_motion(const torch::Tensor& disp_sample, const torch::Tensor& points, const data::BevGrid& grid);
// Checks a (B, 2, H, W) prediction against the batch size and the grid, and that it is finite;
// InputError "<what>: ..." otherwise.
void check_bev_prediction(const torch::Tensor& t, std::size_t batch, const data::BevGrid& grid, const std::string& what);
// Flat cell index i * W + j of each point (int64, N).
torch::Tensor cell_index(const torch::Tensor& points, const data::BevGrid& grid);

struct LossPreset {
  MotionLossOptions options;
};
// chamfer_l2, chamfer_l1, chamfer_wl, chamfer_gm, multiframe_gm, ccd_l1, ccd_cvpr, rccd, rccd_smooth.
const Registry<LossPreset>& loss_presets();

}  // namespace motionlab::loss

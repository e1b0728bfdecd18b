// FG/BG cross-entropy on partially annotated points ([P] eq. cls, identical to [C]): each labelled point
// takes the logits of its cell; weight 1 for FG and alpha_bg for BG; normalised by the labelled count.
#pragma once

#include <torch/types.h>

#include <vector>

#include "data/bev_grid.hpp"

namespace motionlab::loss {

// Internal label codes of the reference: 1 = BG, 2 = FG, 3 = unannotated.
constexpr std::uint8_t kLabelBg = 1, kLabelFg = 2, kLabelNone = 3;

struct SegLossSample {
  torch::Tensor points;  // (N, 3) float32, current frame
  torch::Tensor labels;  // (N) uint8 in {1, 2, 3}
  double weight = 1.0;   // omega of WeakMotion-NG (1 for the annotated frame, 0 otherwise)
};

// logits: (B, 2, H, W), channel 0 = BG. Batch value = mean over all B samples (samples without labels,
// or with omega = 0, contribute 0).
torch::Tensor fgbg_seg_loss(const torch::Tensor& logits, const std::vector<SegLossSample>& batch, double alpha_bg,
                            const data::BevGrid& grid);

}  // namespace motionlab::loss

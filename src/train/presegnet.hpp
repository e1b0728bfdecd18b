// Stage 1 of WeakMotion-FB (and the CVPR WeakMotion): PreSegNet trained on the partially labelled keyframes
// of the training split, selected by its validation FG + overall accuracy over the last 10 epochs, then
// run over every training sample's three keyframes to give the FG masks that supervise the motion stage.
#pragma once

#include "train/method.hpp"

namespace motionlab::train {

// Trains PreSegNet (resuming like any stage) and fills c.predicted_fg; false when it diverged.
bool presegnet_stage(Context& c, const RunFolder& run);

// FG/BG of every in-range point of the three keyframes of every sample in `items`, by `net` (eval mode, or
// train mode: the reference quirk) on each frame's own BEV in the current frame's coordinates.
void predict_fg_masks(Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& items);

}  // namespace motionlab::train

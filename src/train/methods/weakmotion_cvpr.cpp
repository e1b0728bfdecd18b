// The CVPR'23 WeakMotion: WeakMotion-FB's supervision (PreSegNet FG masks, FG/BG head); what differs is the
// loss, the public CCD (loss.preset: ccd_cvpr in its experiment files).
#include "train/methods/methods.hpp"

namespace motionlab::train::methods {

std::shared_ptr<const Method> weakmotion_cvpr() { return std::make_shared<Foreground>(); }

}  // namespace motionlab::train::methods

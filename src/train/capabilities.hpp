// What this build can train on, for `motionlab --version`: a torch-free declaration (the CLI's torch-free
// files include it), defined in the torch library (distributed.cpp).
#pragma once

#include <string>

namespace motionlab::train {

// "devices: cpu, cuda (1 GPU); data-parallel: gloo, nccl" (the GPUs this process sees now).
std::string capabilities_line();

}  // namespace motionlab::train

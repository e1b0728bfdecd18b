// Precompiled header: the LibTorch headers dominate compile time, so every torch target reuses this.
#pragma once
#include <torch/torch.h>

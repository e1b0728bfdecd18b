// Logging on stderr through spdlog, with one format for motionlab's messages and LibTorch's warnings.
#pragma once

#include <spdlog/spdlog.h>

#include <string>

namespace motionlab {

// Sets up the default logger (stderr, "[HH:MM:SS.mmm] [level] message"). Level names as in spdlog.
void init_logging(const std::string& level = "info");
void set_log_level(const std::string& level);  // throws InputError on an unknown level

// Routes LibTorch's TORCH_WARN messages into the logger (defined in log_torch.cpp; no-op without torch).
void forward_torch_warnings();

}  // namespace motionlab

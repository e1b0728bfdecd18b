// SIGTERM and SIGINT as a request to stop: the first one sets a flag that long work checks at its safe
// points (between samples, batches, scenes, runs), so the command removes its temp files, leaves its state
// resumable and exits 128 + the signal (130 for SIGINT, 143 for SIGTERM) with one line. A second signal
// ends the process at once (the default action).
#pragma once

#include <string>

#include "core/error.hpp"

namespace motionlab {

// Installed by the command line before any work (idempotent).
void install_stop_handlers();
// The signal that asked to stop (SIGTERM, SIGINT), or 0.
int stop_signal();
inline bool stop_requested() { return stop_signal() != 0; }
// For tests: forget a request.
void clear_stop_request();

// Thrown at a safe point after a stop request; its exit code is 128 + the signal.
class Interrupted : public Error {
 public:
  Interrupted(int signal, const std::string& what);
};

// Throws Interrupted("<what>") when a stop was requested.
void throw_if_stopped(const std::string& what);

}  // namespace motionlab

// `train --nproc N`: N ranks of one data-parallel training on this machine, each a child motionlab with
// RANK / WORLD_SIZE / LOCAL_RANK / MASTER_ADDR=127.0.0.1 / MASTER_PORT (a free port) in its environment.
#pragma once

#include <string>
#include <vector>

namespace motionlab::cli {

// Runs `args` (args[0]: the executable) as `nproc` ranks and waits for them. A rank that dies by a
// signal or fails while the others run is named in one line on stderr; the others get `grace_s` seconds
// to stop on their own (they see the lost rank at their next collective), then are killed. Returns 0
// when every rank succeeded, else the first failing rank's exit code (1 for a signal). The ranks die
// with the launcher.
int launch_ranks(int nproc, const std::vector<std::string>& args, int grace_s);

}  // namespace motionlab::cli

// What differs between the two executables around the parser (cli.cpp): the torch-free `motionlab`
// (runtime_front.cpp) and motionlab-torch (runtime_torch.cpp). One declaration, two definitions.
#pragma once

#include <exception>
#include <string>

namespace motionlab::cli {

// Before parsing (argv as main got it): motionlab-torch re-executes the commands that compute with
// passive OpenMP waiting (core/process.hpp); the front end has no OpenMP.
void before_parse(int argc, char** argv);

// The `devices:` line of --version. The front end knows it from the build where LibTorch has no CUDA;
// with CUDA it runs `motionlab-torch --version` (which counts the GPUs) and does not return.
std::string devices_line();

// After parsing, before the command: logging of LibTorch's warnings and its thread count (motionlab-torch).
void init_runtime(int threads);

// A LibTorch exception's one-line message ("libtorch: ..."), or "" for any other exception.
std::string torch_error(const std::exception& e, bool verbose);

}  // namespace motionlab::cli

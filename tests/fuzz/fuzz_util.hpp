// Shared by the libFuzzer targets: a scratch folder per process (in /dev/shm when it exists) for the readers
// that take a path, and the rule every target enforces: a reader either returns or throws motionlab's
// InputError (or RuntimeFailure); any other exception, a crash, a leak or undefined behaviour is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.hpp"

namespace motionlab::fuzz {

inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    auto d = base / ("motionlab-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void write_bytes(const std::filesystem::path& p, const std::uint8_t* data, std::size_t n) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), std::streamsize(n));
}

// Runs `fn`; motionlab's own errors are the expected answer to bad bytes, anything else aborts (a finding).
template <class F>
void expect_clean(F&& fn) {
  try {
    fn();
  } catch (const motionlab::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: an exception that is not a motionlab error escaped the reader: %s\n", e.what());
    std::abort();
  }
}

}  // namespace motionlab::fuzz

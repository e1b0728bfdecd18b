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
#include <iterator>
#include <string>
#include <vector>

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

// A valid set of files copied once into scratch()/`folder`; each input replaces one of them (the first byte
// picks which) and put() restores it afterwards. For readers that take a folder of several files.
class FileSet {
 public:
  FileSet(const std::filesystem::path& from, const std::string& folder, std::vector<std::string> names)
      : dir_(scratch() / folder), names_(std::move(names)) {
    std::filesystem::create_directories(dir_);
    for (const auto& n : names_) {
      std::ifstream in(from / n, std::ios::binary);
      originals_.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      std::ofstream(dir_ / n, std::ios::binary) << originals_.back();
    }
  }
  const std::filesystem::path& dir() const { return dir_; }
  // Writes data[1..] over the file data[0] picks; returns its index.
  std::size_t replace(const std::uint8_t* data, std::size_t size) const {
    const std::size_t which = data[0] % names_.size();
    write_bytes(dir_ / names_[which], data + 1, size - 1);
    return which;
  }
  void restore(std::size_t which) const {
    std::ofstream(dir_ / names_[which], std::ios::binary | std::ios::trunc) << originals_[which];
  }

 private:
  std::filesystem::path dir_;
  std::vector<std::string> names_;
  std::vector<std::string> originals_;
};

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

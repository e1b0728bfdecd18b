// Errors that carry the process exit code of the command-line contract (0 ok, 1 runtime, 2 bad input,
// 3 training diverged).
#pragma once

#include <stdexcept>
#include <string>

namespace motionlab {

enum class ExitCode : int { kOk = 0, kRuntime = 1, kBadInput = 2, kDiverged = 3 };

// Base of every error motionlab raises on purpose. The message is one line, meant for the user.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// Bad input from the user: a config, a file, a flag. Exit code 2.
class InputError : public Error {
 public:
  explicit InputError(const std::string& message) : Error(ExitCode::kBadInput, message) {}
};

// Something failed while doing valid work (I/O, numerical divergence, ...). Exit code 1.
class RuntimeFailure : public Error {
 public:
  explicit RuntimeFailure(const std::string& message) : Error(ExitCode::kRuntime, message) {}
};

}  // namespace motionlab

// Progress of long work: on a terminal a redrawn bar with rate and ETA; otherwise (logs, CI) a line
// every few seconds, so that captured output stays readable.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <ostream>
#include <string>

namespace motionlab {

struct ProgressOptions {
  std::ostream* out = nullptr;          // default: std::cerr
  int tty = -1;                         // -1: detect on stderr; 0/1: force
  double log_interval_s = 10.0;         // non-TTY: seconds between lines
  double redraw_interval_s = 0.1;       // TTY: seconds between redraws
  std::function<double()> clock;        // seconds; default: steady clock (tests inject their own)
  std::string unit = "it";
};

class Progress {
 public:
  Progress(std::string label, std::int64_t total, ProgressOptions options = {});
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(std::int64_t n = 1);         // thread-safe
  void set_status(const std::string& text);  // shown after the counters, e.g. the loss terms
  void finish();                             // final line; idempotent
  std::int64_t done() const { return done_.load(); }

  // "00:42", "1:02:03"
  static std::string format_duration(double seconds);

 private:
  void render(bool final);
  std::string line(double now) const;

  std::string label_;
  std::int64_t total_;
  ProgressOptions opt_;
  bool tty_;
  std::atomic<std::int64_t> done_{0};
  std::mutex mu_;
  std::string status_;
  double start_, last_render_;
  bool finished_ = false;
};

}  // namespace motionlab

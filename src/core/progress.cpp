#include "core/progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <sstream>

#include <spdlog/spdlog.h>

namespace motionlab {

namespace {
double steady_seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}
}  // namespace

std::string Progress::format_duration(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--";
  const long t = long(s + 0.5);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

Progress::Progress(std::string label, std::int64_t total, ProgressOptions options)
    : label_(std::move(label)), total_(total), opt_(std::move(options)) {
  if (!opt_.out) opt_.out = &std::cerr;
  if (!opt_.clock) opt_.clock = steady_seconds;
  tty_ = opt_.tty < 0 ? ::isatty(STDERR_FILENO) == 1 : opt_.tty == 1;
  start_ = last_render_ = opt_.clock();
}

Progress::~Progress() { finish(); }

void Progress::advance(std::int64_t n) {
  done_ += n;
  const double now = opt_.clock();
  std::lock_guard<std::mutex> lock(mu_);
  if (finished_) return;
  const double interval = tty_ ? opt_.redraw_interval_s : opt_.log_interval_s;
  // The last step is left to finish(), so the final state is printed once.
  if (now - last_render_ >= interval && (total_ <= 0 || done_.load() < total_)) {
    last_render_ = now;
    render(false);
  }
}

void Progress::set_status(const std::string& text) {
  std::lock_guard<std::mutex> lock(mu_);
  status_ = text;
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mu_);
  if (finished_) return;
  finished_ = true;
  render(true);
}

std::string Progress::line(double now) const {
  const std::int64_t d = done_.load();
  const double elapsed = now - start_;
  const double rate = elapsed > 0 ? double(d) / elapsed : 0.0;
  std::ostringstream s;
  s << label_ << " ";
  if (total_ > 0) {
    const double frac = std::min(1.0, double(d) / double(total_));
    if (tty_) {
      const int width = 24;
      const int fill = int(frac * width);
      s << "[" << std::string(std::size_t(fill), '#') << std::string(std::size_t(width - fill), '.') << "] ";
    }
    s << d << "/" << total_ << " (" << int(frac * 100) << "%)";
  } else {
    s << d;
  }
  char r[32];
  std::snprintf(r, sizeof r, "%.3g", rate);
  s << " " << r << " " << opt_.unit << "/s, elapsed " << format_duration(elapsed);
  if (total_ > 0 && d < total_) s << ", ETA " << format_duration(rate > 0 ? double(total_ - d) / rate : -1);
  if (!status_.empty()) s << " | " << status_;
  return s.str();
}

void Progress::render(bool final) {
  const std::string text = line(opt_.clock());
  if (tty_) {
    *opt_.out << "\r\033[K" << text;
    if (final) *opt_.out << "\n";
    opt_.out->flush();
  } else if (opt_.out == &std::cerr) {
    spdlog::info("{}", text);
  } else {
    *opt_.out << text << "\n";
  }
}

}  // namespace motionlab

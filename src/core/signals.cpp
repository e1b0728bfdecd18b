#include "core/signals.hpp"

#include <signal.h>
#include <string.h>

#include <atomic>

namespace motionlab {

namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the flag is set from a signal handler");

void on_stop(int sig) {
  if (g_signal.exchange(sig) != 0) {  // the second one: the default action, now
    ::signal(sig, SIG_DFL);
    ::raise(sig);
  }
}

}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // reads and writes go on; the waits that must see the flag poll it
  ::sigaction(SIGTERM, &sa, nullptr);
  ::sigaction(SIGINT, &sa, nullptr);
}

int stop_signal() { return g_signal.load(std::memory_order_relaxed); }

void clear_stop_request() { g_signal = 0; }

Interrupted::Interrupted(int signal, const std::string& what)
    : Error(static_cast<ExitCode>(128 + signal),
            std::string("stopped by ") + (signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : strsignal(signal)) +
                ": " + what) {}

void throw_if_stopped(const std::string& what) {
  if (const int s = stop_signal()) throw Interrupted(s, what);
}

}  // namespace motionlab

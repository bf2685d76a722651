#include "aie/pipeline/stop_signals.hpp"

#include <stdexcept>

namespace aie::pipeline {

namespace {

static_assert(std::atomic<int>::is_always_lock_free, "the signal handler stores into an atomic int");

std::atomic<int> g_received{0};
std::atomic<bool> g_installed{false};

void restore_default(int signal) {
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(signal, &dfl, nullptr);  // async-signal-safe
}

extern "C" void on_stop_signal(int signal) {
  g_received.store(signal);
  restore_default(SIGINT);
  restore_default(SIGTERM);
}

}  // namespace

StopSignals::StopSignals() {
  if (g_installed.exchange(true)) throw std::logic_error("StopSignals: already installed");
  g_received.store(0);
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaddset(&action.sa_mask, SIGINT);
  sigaddset(&action.sa_mask, SIGTERM);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &previous_int_);
  sigaction(SIGTERM, &action, &previous_term_);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &previous_int_, nullptr);
  sigaction(SIGTERM, &previous_term_, nullptr);
  g_installed.store(false);
}

const std::atomic<int>& StopSignals::received() const { return g_received; }

}  // namespace aie::pipeline

#include "tools/stop_signal.hpp"

#include <csignal>

namespace mrnav::tools {
namespace {

volatile std::sig_atomic_t g_signal = 0;

void on_stop_signal(int signal) { g_signal = signal; }

}  // namespace

void catch_stop_signals() {
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
}

void restore_stop_signals() {
  std::signal(SIGTERM, SIG_DFL);
  std::signal(SIGINT, SIG_DFL);
}

int stop_signal() { return g_signal; }

const char* stop_signal_name() { return g_signal == SIGINT ? "SIGINT" : "SIGTERM"; }

}  // namespace mrnav::tools

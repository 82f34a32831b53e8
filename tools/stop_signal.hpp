#pragma once
// SIGTERM/SIGINT during a long-running command (navigate, scanner-emulator):
// the command notices, stops at its next check, and still writes its outputs
// or summary, instead of dying by the signal.

namespace mrnav::tools {

// Installs the handlers; from then on stop_signal() returns the signal once one arrived.
void catch_stop_signals();
// Back to the default action (a second signal then ends the process).
void restore_stop_signals();
// 0 until SIGTERM or SIGINT arrived, then that signal.
int stop_signal();
// "SIGTERM" / "SIGINT".
const char* stop_signal_name();

}  // namespace mrnav::tools

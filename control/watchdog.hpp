#pragma once
// The safety watchdog of the closed loop: any fault of a cycle -- the
// target lost, a frame late or missing, the localiser failing, a command outside
// the limits -- zeroes propulsion for the next cycle and is recorded as an Event.
// Faults are values here, not exceptions (STYLE.md: the real-time loop does not throw).

#include <optional>
#include <string>
#include <vector>

#include "control/gradient_limiter.hpp"
#include "mri/scanner.hpp"

namespace mrnav::control {

struct Event {
  double time_s = 0.0;  // scanner clock
  std::string kind;     // "lost_target" | "late_frame" | "missing_frame" | "localizer_failure" | "command_outside_limits"
                        // | "scanner_lost" (the navigator: Scanner::gone(), the run ends)
  std::string detail;
};

struct WatchdogOptions {
  double late_tolerance_s = 0.05;  // a frame is late when arrival - end exceeds this
};

// What one cycle saw; the watchdog judges it.
struct CycleObservation {
  double time_s = 0.0;  // when the verdict is made (scanner clock)
  bool target_lost = false;
  std::optional<mri::AcquiredFrame> frame_timing;  // end_s and arrival_s are used; none: the frame is missing
  std::string missing_detail;                       // why acquire failed
  std::optional<std::string> localizer_error;       // set when the localiser threw
  const mri::GradientWaveform* command = nullptr;   // checked against the limits when set
};

struct WatchdogVerdict {
  bool zero_propulsion = false;  // for the next cycle
  std::vector<Event> events;
};

// Why a waveform breaks the limits, or none: amplitude |G| at the breakpoints, slew per axis, and
// the duty of the waveform alone over windows that start or end at a breakpoint.
std::optional<std::string> limit_violation(const mri::GradientWaveform& waveform, const PropulsionLimits& limits);

class Watchdog {
 public:
  Watchdog(WatchdogOptions options, PropulsionLimits limits);  // validates both (kInvalidInput)
  WatchdogVerdict check(const CycleObservation& observation) const;
  const WatchdogOptions& options() const { return options_; }

 private:
  WatchdogOptions options_;
  PropulsionLimits limits_;
};

}  // namespace mrnav::control

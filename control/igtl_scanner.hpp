#pragma once
// mri::Scanner over OpenIGTLink: the navigation loop runs unchanged
// against a scanner, scanner bridge or `mrnav scanner-emulator` speaking
// control/igtl_protocol.hpp. acquire() sends ACQUIRE and waits for the frame;
// apply() sends PROPULSION. The link is re-established with exponential back-off.
// While it is down nothing is played: acquire() throws (the navigator's watchdog
// records a missing frame and zeroes propulsion) and apply() never throws -- the
// clock moves on by the waveform's duration and that idle time is replayed as
// zero propulsion on the scanner after the reconnect, so both clocks agree.

#include <Eigen/Core>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "control/igtl_connection.hpp"
#include "control/igtl_types.hpp"
#include "core/json.hpp"
#include "mri/scanner.hpp"

namespace mrnav::control::igtl {

struct IgtlScannerOptions {
  std::string host = "127.0.0.1";
  int port = 18944;
  double connect_timeout_s = 1.0;
  double reply_timeout_s = 5.0;      // a frame (imaging plus transfer) must arrive within this
  double backoff_initial_s = 0.05;   // doubled after every failed connect, up to backoff_max_s
  double backoff_max_s = 1.0;
  int connect_attempts_per_call = 3; // then acquire() gives up for this cycle
  double reconnect_budget_s = 10.0;  // wall seconds without a link after which the scanner is gone()
  Limits limits;
  std::size_t max_unsolicited = 1000;  // messages dropped while waiting for one reply before giving up
};

struct LinkEvent {
  double time_s = 0.0;  // scanner clock as the client knows it
  std::string kind;     // "connected" | "disconnected" | "connect_failed" | "dropped_message" | "command_failed"
  std::string detail;
};

class IgtlScanner : public mri::Scanner {
 public:
  // Connects (with back-off) and sends START with `imaging`; throws kUnavailable when the scanner is not there.
  IgtlScanner(IgtlScannerOptions options, const mri::ImagingRequest& imaging);

  mri::AcquiredFrame acquire(const mri::ImagingRequest& request) override;
  // PROJECT; played where the scanner said so in START's ACK ("projections": true).
  bool plays_projections() const override { return projections_; }
  mri::AcquiredProjection acquire_projection(const mri::ProjectionRequest& request) override;
  void apply(const mri::GradientWaveform& waveform) override;
  double time_s() const override { return clock_s_; }
  // Not empty once no link could be made for reconnect_budget_s (wall clock).
  std::string gone() const override;

  // The estimates as POINT "Capsule" and the recent path as TRAJ "Track" (fire and forget; dropped when down).
  void publish(const std::vector<Eigen::Vector3d>& estimates_m, const std::vector<Eigen::Vector3d>& previous_m);
  void send_duty_cycle(double duty_cycle);
  // With a plane set, every acquire() sends it as TRANSFORM PLANE_0 just before its ACQUIRE (fire and
  // forget, so it is in place after a reconnect's START too); nullopt: START's prescription (the default).
  void set_scan_plane(std::optional<Pose> plane) { plane_ = std::move(plane); }
  std::size_t planes_sent() const { return planes_sent_; }
  // STOP; the server's summary from its ACK ({} when the link is down).
  json::Json stop();

  // Ground truth of the last frame and of the last projection (POINT "GroundTruth"; empty when the
  // server sends none).
  const std::vector<Eigen::Vector3d>& ground_truth() const { return truth_m_; }
  const std::vector<Eigen::Vector3d>& projection_ground_truth() const { return projection_truth_m_; }
  const std::vector<LinkEvent>& link_events() const { return events_; }
  // Wall seconds from sending ACQUIRE to the frame's ACK, per frame received.
  const std::vector<double>& frame_round_trip_s() const { return round_trip_s_; }
  bool connected() const { return link_.is_open(); }

 private:
  bool ensure_connected();
  // Sends the command and reads until its ACK (with `frame` or `projection`, what the command returns
  // before it); throws kUnavailable when the link fails (then closed).
  json::Json command(const std::string& name, json::Json body, mri::AcquiredFrame* frame,
                     mri::AcquiredProjection* projection = nullptr);
  void event(const std::string& kind, const std::string& detail);

  IgtlScannerOptions options_;
  json::Json imaging_json_;
  Connection link_;
  double clock_s_ = 0.0;
  double pending_idle_s_ = 0.0;  // played nowhere while the link was down
  double backoff_s_ = 0.0;
  std::uint32_t next_id_ = 1;
  std::vector<Eigen::Vector3d> truth_m_, projection_truth_m_;
  bool projections_ = false;  // the scanner plays them (START's ACK)
  std::vector<LinkEvent> events_;
  std::vector<double> round_trip_s_;
  bool ever_connected_ = false;
  std::optional<std::chrono::steady_clock::time_point> down_since_;  // the first failed connect of an outage
  std::optional<Pose> plane_;
  std::size_t planes_sent_ = 0;
};

}  // namespace mrnav::control::igtl

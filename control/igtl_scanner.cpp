#include "control/igtl_scanner.hpp"

#include <chrono>
#include <thread>

#include "control/igtl_plane.hpp"
#include "control/igtl_protocol.hpp"
#include "control/igtl_types.hpp"
#include "control/navigator_config.hpp"
#include "core/error.hpp"
#include "core/log.hpp"

namespace mrnav::control::igtl {
namespace {

using Clock = std::chrono::steady_clock;

void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::microseconds(static_cast<long long>(s * 1e6))); }

}  // namespace

IgtlScanner::IgtlScanner(IgtlScannerOptions options, const mri::ImagingRequest& imaging)
    : options_(std::move(options)), imaging_json_(imaging_request_to_json(imaging)), backoff_s_(options_.backoff_initial_s) {
  if (!ensure_connected())
    throw Error(ErrorCode::kUnavailable, "igtl scanner: no scanner at " + options_.host + ":" + std::to_string(options_.port) +
                                             (events_.empty() ? "" : " (" + events_.back().detail + ")"));
}

void IgtlScanner::event(const std::string& kind, const std::string& detail) {
  events_.push_back({clock_s_, kind, detail});
  log::info("igtl scanner: ", kind, ": ", detail);
}

std::string IgtlScanner::gone() const {
  if (!down_since_) return {};
  const double down_s = std::chrono::duration<double>(Clock::now() - *down_since_).count();
  if (down_s <= options_.reconnect_budget_s) return {};
  char text[160];
  std::snprintf(text, sizeof text, "no scanner at %s:%d for %.1f s (reconnect budget %.1f s)", options_.host.c_str(), options_.port,
                down_s, options_.reconnect_budget_s);
  return text;
}

bool IgtlScanner::ensure_connected() {
  if (link_.is_open()) return true;
  for (int attempt = 0; attempt < options_.connect_attempts_per_call; ++attempt) {
    try {
      link_ = Connection::connect(options_.host, options_.port, options_.connect_timeout_s);
      // A new session: the sequence, then the time the scanner stood idle while the link was down.
      const json::Json start = command("START", {{"imaging", imaging_json_}}, nullptr);
      projections_ = start.value("projections", false);
      if (pending_idle_s_ > 0.0) {
        command("PROPULSION", {{"gradient_mT_per_m", {0.0, 0.0, 0.0}}, {"duration_ms", pending_idle_s_ * 1e3}}, nullptr);
        pending_idle_s_ = 0.0;
      }
      event("connected", options_.host + ":" + std::to_string(options_.port) + (ever_connected_ ? " (reconnected)" : ""));
      ever_connected_ = true;
      backoff_s_ = options_.backoff_initial_s;
      down_since_.reset();
      return true;
    } catch (const Error& e) {
      link_.close();
      if (!down_since_) down_since_ = Clock::now();
      event("connect_failed", e.what());
      sleep_s(backoff_s_);
      backoff_s_ = std::min(2.0 * backoff_s_, options_.backoff_max_s);
    }
  }
  return false;
}

json::Json IgtlScanner::command(const std::string& name, json::Json body, mri::AcquiredFrame* frame,
                                mri::AcquiredProjection* projection) {
  const std::uint32_t id = next_id_++;
  body["id"] = id;
  link_.send(encode_message(MessageType::kString, name, encode_string(body.dump()), wall_clock_s()), options_.reply_timeout_s);
  const auto deadline = Clock::now() + std::chrono::duration<double>(options_.reply_timeout_s);
  bool have_image = false, have_projection = false;
  std::vector<Eigen::Vector3d> truth;
  for (std::size_t dropped = 0;;) {
    const double left_s = std::chrono::duration<double>(deadline - Clock::now()).count();
    std::optional<Message> m;
    try {
      m = left_s > 0 ? link_.receive(left_s, options_.limits) : std::nullopt;
    } catch (const Error& e) {
      if (!link_.is_open()) throw Error(ErrorCode::kUnavailable, std::string(e.what()));
      event("dropped_message", e.what());  // a bad CRC: the stream is intact, the message is not
      if (++dropped > options_.max_unsolicited) throw Error(ErrorCode::kUnavailable, "igtl scanner: too many bad messages");
      continue;
    }
    if (!m) {
      link_.close();  // a late reply would otherwise be taken for the next one's
      throw Error(ErrorCode::kUnavailable, "igtl scanner: no reply to " + name + " within " + std::to_string(options_.reply_timeout_s) + " s");
    }
    try {
      const std::optional<MessageType> type = message_type(*m);
      const std::string& dev = m->header.device;
      const bool text = type == MessageType::kString || type == MessageType::kCommand;
      if (text && dev == device::kAck) {
        const json::Json ack = json::parse_text(decode_text(*m).text, "igtl ACK");
        if (!ack.is_object() || !ack.contains("id") || ack["id"] != id) continue;  // a stale reply
        if (ack.contains("time_s") && ack["time_s"].is_number()) clock_s_ = ack["time_s"].get<double>();
        if (!ack.value("ok", false))
          throw Error(ErrorCode::kUnavailable, "igtl scanner: " + name + " refused: " + ack.value("error", std::string("no reason")));
        if (frame && !have_image) throw Error(ErrorCode::kUnavailable, "igtl scanner: ACQUIRE acknowledged without a frame");
        if (projection && !have_projection)
          throw Error(ErrorCode::kUnavailable, "igtl scanner: PROJECT acknowledged without a projection");
        if (frame) truth_m_ = truth;
        if (projection) projection_truth_m_ = truth;
        return ack;
      }
      if (frame && type == MessageType::kString && dev == device::kFrameTiming) {
        frame_timing_from_json(json::parse_text(decode_string(*m), "igtl FrameTiming"), *frame, "igtl FrameTiming");
      } else if (frame && type == MessageType::kImage && dev == device::kFrame) {
        frame->image = decode_image(*m);
        have_image = true;
      } else if (projection && type == MessageType::kString && dev == device::kProjection) {
        *projection = projection_from_json(json::parse_text(decode_string(*m), "igtl Projection"), "igtl Projection");
        have_projection = true;
      } else if ((frame || projection) && type == MessageType::kPoint && dev == device::kGroundTruth) {
        for (const PointElement& p : decode_points(*m)) truth.push_back(p.position_m);
      } else if (++dropped > options_.max_unsolicited) {
        link_.close();
        throw Error(ErrorCode::kUnavailable, "igtl scanner: flooded with unsolicited messages");
      }
    } catch (const Error& e) {
      if (e.code() == ErrorCode::kUnavailable) throw;
      event("dropped_message", e.what());
    }
  }
}

mri::AcquiredFrame IgtlScanner::acquire(const mri::ImagingRequest& request) {
  if (!ensure_connected()) throw Error(ErrorCode::kUnavailable, "igtl scanner: link down (" + events_.back().detail + ")");
  json::Json body = {{"propulsion_per_tr", nullptr}};
  if (request.propulsion_per_tr) body["propulsion_per_tr"] = waveform_to_json(*request.propulsion_per_tr);
  const json::Json imaging = imaging_request_to_json(request);
  if (imaging != imaging_json_) body["imaging"] = imaging;
  mri::AcquiredFrame frame;
  const auto t0 = Clock::now();
  try {
    if (plane_) {  // ahead of the ACQUIRE on the same stream: the scanner has it in place for this frame
      link_.send(encode_message(MessageType::kTransform, plane_device(0), encode_transform(*plane_), wall_clock_s()), options_.reply_timeout_s);
      ++planes_sent_;
    }
    command("ACQUIRE", body, &frame);
  } catch (const Error& e) {
    if (!link_.is_open()) event("disconnected", e.what());
    else event("command_failed", e.what());
    throw;
  }
  round_trip_s_.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  return frame;
}

mri::AcquiredProjection IgtlScanner::acquire_projection(const mri::ProjectionRequest& request) {
  if (!ensure_connected()) throw Error(ErrorCode::kUnavailable, "igtl scanner: link down (" + events_.back().detail + ")");
  if (!projections_) throw Error(ErrorCode::kUnavailable, "igtl scanner: the scanner does not play projections");
  const Eigen::Vector3d& a = request.axis;
  const Eigen::Vector3d c = request.center_m * 1e3;
  json::Json body = {{"protocol", projection_protocol_to_json(request.protocol)},
                     {"axis", {a.x(), a.y(), a.z()}},
                     {"center_mm", {c.x(), c.y(), c.z()}},
                     {"propulsion", nullptr}};
  if (request.propulsion) body["propulsion"] = waveform_to_json(*request.propulsion);
  mri::AcquiredProjection p;
  try {
    command("PROJECT", body, nullptr, &p);
  } catch (const Error& e) {
    event(link_.is_open() ? "command_failed" : "disconnected", e.what());
    throw;
  }
  return p;
}

void IgtlScanner::apply(const mri::GradientWaveform& waveform) {
  const double start_s = clock_s_;
  if (ensure_connected()) {
    try {
      command("PROPULSION", waveform_to_json(waveform), nullptr);
      return;
    } catch (const Error& e) {
      event(link_.is_open() ? "command_failed" : "disconnected", e.what());
    }
  }
  if (link_.is_open()) return;  // refused: the scanner's clock came with its ACK
  // Not played: the scanner stands idle while the link is down; replayed as idle time after the reconnect.
  clock_s_ = start_s + waveform.duration_s();
  pending_idle_s_ += waveform.duration_s();
}

void IgtlScanner::publish(const std::vector<Eigen::Vector3d>& estimates_m, const std::vector<Eigen::Vector3d>& previous_m) {
  if (!link_.is_open() || estimates_m.empty()) return;
  std::vector<PointElement> points;
  std::vector<TrajectoryElement> track;
  for (std::size_t i = 0; i < estimates_m.size(); ++i) {
    PointElement p;
    p.name = "capsule " + std::to_string(i);
    p.owner = "mrnav";
    p.position_m = estimates_m[i];
    points.push_back(p);
    if (i < previous_m.size()) {
      TrajectoryElement t;
      t.name = "capsule " + std::to_string(i);
      t.owner = "mrnav";
      t.entry_m = previous_m[i];
      t.target_m = estimates_m[i];
      track.push_back(t);
    }
  }
  try {
    link_.send(encode_message(MessageType::kPoint, device::kCapsule, encode_points(points), wall_clock_s()), options_.reply_timeout_s);
    if (!track.empty()) link_.send(encode_message(MessageType::kTrajectory, device::kTrack, encode_trajectory(track), wall_clock_s()), options_.reply_timeout_s);
  } catch (const Error& e) {
    event("disconnected", e.what());
  }
}

void IgtlScanner::send_duty_cycle(double duty_cycle) {
  if (!link_.is_open()) return;
  try {
    command("DUTY_CYCLE", {{"duty_cycle", duty_cycle}}, nullptr);
  } catch (const Error& e) {
    event(link_.is_open() ? "command_failed" : "disconnected", e.what());
  }
}

json::Json IgtlScanner::stop() {
  if (!link_.is_open() && !gone().empty()) return json::Json::object();  // no more waiting for a lost scanner
  if (!ensure_connected()) return json::Json::object();
  try {
    const json::Json ack = command("STOP", json::Json::object(), nullptr);
    link_.close();
    return ack.value("summary", json::Json::object());
  } catch (const Error& e) {
    event("command_failed", e.what());
    return json::Json::object();
  }
}

}  // namespace mrnav::control::igtl

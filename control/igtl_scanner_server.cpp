#include "control/igtl_scanner_server.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include "control/igtl_protocol.hpp"
#include "control/igtl_types.hpp"
#include "control/navigator_config.hpp"
#include "core/error.hpp"
#include "core/log.hpp"

namespace mrnav::control::igtl {
namespace {

void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::microseconds(static_cast<long long>(s * 1e6))); }

struct Disconnect {};  // the injected fault: drop the link now

}  // namespace

ScannerServer::ScannerServer(mri::Scanner& scanner, mri::ImagingRequest imaging, ScannerServerOptions options, Truth truth,
                             Summary summary, Truth projection_truth)
    : scanner_(scanner),
      imaging_(std::move(imaging)),
      options_(std::move(options)),
      truth_(std::move(truth)),
      summary_(std::move(summary)),
      projection_truth_(std::move(projection_truth)) {
  imaging_.propulsion_per_tr.reset();
  listener_ = std::make_unique<WaitingClients>(options_.bind_host, options_.port, options_.waiting);
  port_ = listener_->port();
}

ScannerServer::~ScannerServer() = default;

void ScannerServer::serve(const std::function<bool()>& keep_going) {
  for (;;) {
    if (keep_going && !keep_going()) return;
    std::optional<Connection> link = listener_->next(0.2);
    if (!link) continue;
    log::info("scanner server: client connected");
    bool stop = false;
    try {
      stop = session(*link, keep_going);
    } catch (const Disconnect&) {
      link->close();
      silent_closed_before_ = silent_closed();
      listener_.reset();  // nobody can connect during the outage
      log::info("scanner server: injected disconnect for ", options_.faults.disconnect_for_s, " s");
      sleep_s(options_.faults.disconnect_for_s);
      listener_ = std::make_unique<WaitingClients>(options_.bind_host, port_, options_.waiting);
      continue;
    }
    if (stop && options_.once) return;
  }
}

std::size_t ScannerServer::silent_closed() const {
  return silent_closed_before_ + (listener_ ? listener_->stats().never_spoke() : 0);
}

bool ScannerServer::session(Connection& link, const std::function<bool()>& keep_going) {
  constexpr double kPoll_s = 0.2;  // how often keep_going is asked while the client is quiet
  double idle_s = 0.0;
  for (;;) {
    if (keep_going && !keep_going()) return false;
    std::optional<Message> m;
    try {
      m = link.receive(std::min(kPoll_s, options_.idle_timeout_s - idle_s), options_.limits);
      if (!m && (idle_s += kPoll_s) < options_.idle_timeout_s) continue;
      if (m) idle_s = 0.0;
    } catch (const Error& e) {
      ++dropped_[e.code() == ErrorCode::kUnavailable ? "link" : "bad message"];
      if (!link.is_open()) {
        log::info("scanner server: client gone: ", e.what());
        return false;
      }
      continue;  // a bad CRC: dropped, the stream is intact
    }
    if (!m) {
      log::info("scanner server: client idle for ", options_.idle_timeout_s, " s, dropped");
      return false;
    }
    const std::string& type = m->header.type;
    std::string name;
    json::Json body;
    try {
      const std::optional<MessageType> kind = message_type(*m);
      if (!kind) {
        ++dropped_["unknown type " + type];
        continue;
      }
      switch (*kind) {
        case MessageType::kString:
        case MessageType::kCommand: {  // a command: parsed here, run below
          if (*kind == MessageType::kString) name = m->header.device;  // a STRING we cannot read is still refused by name
          TextMessage t = decode_text(*m);
          name = std::move(t.name);
          body = json::parse_text(t.text, "igtl " + name);
          break;
        }
        case MessageType::kTransform:
          if (const std::optional<std::size_t> plane = plane_index(m->header.device)) {
            set_plane(*m, *plane);
            continue;
          }
          decode_transform(*m);  // checked, then only counted: the scanner console would show them
          ++received_[type + " " + m->header.device];
          continue;
        case MessageType::kPoint:
        case MessageType::kTrajectory:
          if (*kind == MessageType::kPoint) decode_points(*m);
          else decode_trajectory(*m);
          ++received_[type + " " + m->header.device];
          continue;
        case MessageType::kImage:  // the scanner sends images, it does not take them
          ++dropped_["unknown type " + type];
          continue;
      }
    } catch (const Error& e) {
      ++dropped_["bad message"];
      log::info("scanner server: dropped ", type, " \"", m->header.device, "\": ", e.what());
      if (name.empty()) continue;
      body = nullptr;  // a command we cannot read: refused below
    }
    ++received_[type + " " + name];
    const json::Json id = body.is_object() && body.contains("id") ? body["id"] : json::Json(nullptr);
    bool stop = false;
    json::Json ack;
    try {
      if (!body.is_object()) throw Error(ErrorCode::kInvalidInput, "igtl " + name + ": the text is not a JSON object");
      json::Json args = body;
      args.erase("id");
      ack = handle(name, args, link, stop);
      ack["ok"] = true;
    } catch (const Disconnect&) {
      throw;
    } catch (const std::exception& e) {
      ack = {{"ok", false}, {"error", e.what()}};
    }
    ack["command"] = name;
    ack["id"] = id;
    ack["time_s"] = scanner_.time_s();
    try {
      // A STRING holds 65535 bytes; a longer ACK (STOP's summary) goes as a COMMAND named ACK.
      const std::string text = ack.dump();
      link.send(text.size() <= 65535 ? encode_message(MessageType::kString, device::kAck, encode_string(text), wall_clock_s())
                                     : encode_message(MessageType::kCommand, device::kAck, encode_command({0, device::kAck, text, kUtf8}), wall_clock_s()),
                5.0);
    } catch (const Error&) {
      return stop;
    }
    if (stop) return true;
  }
}

void ScannerServer::send_truth(const std::vector<Eigen::Vector3d>& truth, Connection& link, double t) const {
  std::vector<PointElement> points;
  for (const Eigen::Vector3d& p : truth) {
    PointElement e;
    e.name = "capsule " + std::to_string(points.size());
    e.group = "GroundTruth";
    e.owner = "emulator";
    e.position_m = p;
    points.push_back(e);
  }
  link.send(encode_message(MessageType::kPoint, device::kGroundTruth, encode_points(points), t), 5.0);
}

void ScannerServer::set_plane(const Message& m, std::size_t n) {
  const std::string what = "TRANSFORM " + m.header.device;
  PlaneSnap snap;
  try {
    snap = snap_plane(decode_transform(m), options_.planes);
  } catch (const Error& e) {  // a NaN or infinite entry, a body that is not 48 bytes
    snap.refusal = e.code() == ErrorCode::kDataLoss ? "bad size" : "not finite";
    snap.detail = e.what();
  }
  if (!snap.plane) {  // fire and forget: no ACK to refuse it in; the previous plane stays
    ++dropped_[what + ": " + snap.refusal];
    log::info("scanner server: refused ", what, ": ", snap.refusal, snap.detail.empty() ? "" : " (" + snap.detail + ")");
    return;
  }
  planes_[n] = snap.plane;
  ++received_[what];
}

json::Json ScannerServer::handle(const std::string& name, const json::Json& body, Connection& link, bool& stop) {
  const ServerFaults& f = options_.faults;
  if (f.disconnect_at_s >= 0.0 && !disconnected_ && scanner_.time_s() >= f.disconnect_at_s) {
    disconnected_ = true;
    throw Disconnect{};
  }
  if (name == "START") {
    json::ObjectReader r(body, "igtl START");
    if (r.has("imaging")) imaging_ = read_imaging_request(r.child("imaging"), "igtl START.imaging");
    r.finish();
    planes_ = {};
    return {{"projections", scanner_.plays_projections()}};
  }
  if (name == "ACQUIRE") {
    json::ObjectReader r(body, "igtl ACQUIRE");
    mri::ImagingRequest request = imaging_;
    if (r.has("imaging")) request = read_imaging_request(r.child("imaging"), "igtl ACQUIRE.imaging");
    json::Json lobe;
    r.optional("propulsion_per_tr", lobe);
    std::optional<std::size_t> plane;
    if (r.has("plane")) {
      const json::Json& p = r.child("plane");
      if (!p.is_number_unsigned() || p.get<std::size_t>() >= kScanPlanes)
        throw Error(ErrorCode::kInvalidInput, "igtl ACQUIRE.plane: expected 0, 1 or 2");
      plane = p.get<std::size_t>();
      if (!planes_[*plane]) throw Error(ErrorCode::kInvalidInput, "igtl ACQUIRE.plane: " + plane_device(*plane) + " has not been set");
    }
    r.finish();
    if (!plane && planes_[0]) plane = 0;
    if (plane) {
      request.params.encoding.plane = planes_[*plane]->plane;
      request.params.encoding.center_m = planes_[*plane]->center_m;
    }
    if (!lobe.is_null()) request.propulsion_per_tr = waveform_from_json(lobe, "igtl ACQUIRE.propulsion_per_tr");
    mri::AcquiredFrame frame = scanner_.acquire(request);
    ++frames_;
    if (f.drop_every > 0 && frames_ % f.drop_every == 0) throw Error(ErrorCode::kUnavailable, "frame dropped (injected fault)");
    if (f.stall_at_s >= 0.0 && !stalled_ && frame.end_s >= f.stall_at_s) {
      stalled_ = true;
      sleep_s(f.stall_s);
      scanner_.apply(mri::GradientWaveform::zero(f.stall_s));
      frame.arrival_s += f.stall_s;
    }
    const double t = wall_clock_s();
    link.send(encode_message(MessageType::kString, device::kFrameTiming, encode_string(frame_timing_to_json(frame).dump()), t), 5.0);
    link.send(encode_message(MessageType::kImage, device::kFrame, encode_image(frame.image), t), 5.0);
    if (truth_) send_truth(truth_(), link, t);
    json::Json ack = {{"frame", frame.index}};
    if (plane) ack["plane"] = *plane;
    return ack;
  }
  if (name == "PROJECT") {
    json::ObjectReader r(body, "igtl PROJECT");
    mri::ProjectionRequest request;
    request.protocol = read_projection_protocol(r.child("protocol"), "igtl PROJECT.protocol");
    request.axis = read_vec3(r, "axis", 1.0, "igtl PROJECT");
    if (std::abs(request.axis.norm() - 1.0) > 1e-6) throw Error(ErrorCode::kInvalidInput, "igtl PROJECT.axis: not a unit vector");
    request.center_m = read_vec3(r, "center_mm", 1e-3, "igtl PROJECT");
    json::Json lobe;
    r.optional("propulsion", lobe);
    r.finish();
    if (!lobe.is_null()) request.propulsion = waveform_from_json(lobe, "igtl PROJECT.propulsion");
    const mri::AcquiredProjection p = scanner_.acquire_projection(request);  // kUnavailable where it plays none: refused
    ++projections_;
    const double t = wall_clock_s();
    link.send(encode_message(MessageType::kString, device::kProjection, encode_string(projection_to_json(p).dump()), t), 5.0);
    if (projection_truth_) send_truth(projection_truth_(), link, t);
    return {{"projection", p.index}};
  }
  if (name == "PROPULSION") {
    scanner_.apply(waveform_from_json(body, "igtl PROPULSION"));
    return json::Json::object();
  }
  if (name == "DUTY_CYCLE") {
    json::ObjectReader r(body, "igtl DUTY_CYCLE");
    duty_cycle_ = r.required<double>("duty_cycle");
    r.finish();
    return json::Json::object();
  }
  if (name == "STOP") {
    stop = true;
    json::Json ack = json::Json::object();
    if (summary_) ack["summary"] = summary_();
    return ack;
  }
  throw Error(ErrorCode::kInvalidInput, "igtl: unknown command \"" + name + "\"");
}

}  // namespace mrnav::control::igtl

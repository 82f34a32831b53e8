#pragma once
// Any mri::Scanner served over OpenIGTLink (control/igtl_protocol.hpp): the
// server side of `mrnav scanner-emulator` (a SimulatedScanner behind it) and a
// template for a scanner bridge. One client at a time (the first that speaks:
// idle connections are closed meanwhile, control/waiting_clients.hpp); messages are handled one
// by one as they arrive (memory bounded by the link's Limits), bad or unknown
// messages are dropped and counted, bad commands are refused in their ACK.
// Scan planes: TRANSFORM PLANE_0..2 sets plane n (snapped to the axial, coronal or sagittal
// plane, or refused and counted: control/igtl_plane.hpp); an ACQUIRE images PLANE_0, or the plane
// its JSON names ("plane": n), and START clears them (a new session images START's prescription).
// Injected faults for the tests: a disconnect (listener closed for a while), a
// delivery stall, dropped frames.

#include <Eigen/Core>
#include <array>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "control/igtl_connection.hpp"
#include "control/igtl_plane.hpp"
#include "control/waiting_clients.hpp"
#include "core/json.hpp"
#include "mri/scanner.hpp"

namespace mrnav::control::igtl {

struct ServerFaults {
  double disconnect_at_s = -1.0;  // scanner clock; < 0: never
  double disconnect_for_s = 1.0;  // wall seconds nobody can connect
  double stall_at_s = -1.0;       // the first frame at or after this clock is delivered late
  double stall_s = 0.5;           // by this much (the scanner idles meanwhile)
  std::size_t drop_every = 0;     // every n-th frame is acquired but never delivered (0: none)
};

struct ScannerServerOptions {
  std::string bind_host = "127.0.0.1";
  int port = 18944;  // 0: any free port (see port())
  Limits limits;
  double idle_timeout_s = 60.0;  // a client silent this long in its session is dropped
  WaitingOptions waiting;        // connections that have not spoken yet (control/waiting_clients.hpp)
  bool once = true;              // serve() returns after the first STOP
  ServerFaults faults;
  PlaneSnapOptions planes;  // what a PLANE_n TRANSFORM may be
};

class ScannerServer {
 public:
  using Truth = std::function<std::vector<Eigen::Vector3d>()>;  // every capsule at the last frame's k-space centre
  using Summary = std::function<json::Json()>;                   // sent with STOP's ACK
  // `projection_truth`: every capsule at the last projection's echo.
  ScannerServer(mri::Scanner& scanner, mri::ImagingRequest imaging, ScannerServerOptions options, Truth truth = {},
                Summary summary = {}, Truth projection_truth = {});
  ~ScannerServer();
  int port() const { return port_; }
  // Serves clients until a STOP (options.once) or until `keep_going` returns false (checked every
  // 0.2 s, in a client's session too).
  void serve(const std::function<bool()>& keep_going = {});
  // Messages by "TYPE device" (POINT Capsule, TRAJ Track, TRANSFORM PLANE_0, ...), and dropped ones by
  // reason (a refused plane: "TRANSFORM PLANE_n: oblique", ...).
  const std::map<std::string, std::size_t>& received() const { return received_; }
  const std::map<std::string, std::size_t>& dropped() const { return dropped_; }
  // Connections closed before they spoke: silent too long, or beyond WaitingOptions::max_waiting.
  std::size_t silent_closed() const;

 private:
  bool session(Connection& link, const std::function<bool()>& keep_going);  // true: STOP received
  json::Json handle(const std::string& name, const json::Json& body, Connection& link, bool& stop);
  void set_plane(const Message& m, std::size_t n);
  void send_truth(const std::vector<Eigen::Vector3d>& truth, Connection& link, double t) const;

  mri::Scanner& scanner_;
  mri::ImagingRequest imaging_;
  ScannerServerOptions options_;
  Truth truth_;
  Summary summary_;
  Truth projection_truth_;
  std::unique_ptr<WaitingClients> listener_;
  int port_ = 0;
  std::size_t frames_ = 0, projections_ = 0, silent_closed_before_ = 0;  // the last: by listeners closed in an outage
  bool disconnected_ = false, stalled_ = false;
  double duty_cycle_ = 0.0;
  std::array<std::optional<ScanPlane>, kScanPlanes> planes_;
  std::map<std::string, std::size_t> received_, dropped_;
};

}  // namespace mrnav::control::igtl

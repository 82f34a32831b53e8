// The OpenIGTLink link on loopback: IgtlScanner (client) against ScannerServer
// serving a fake scanner in a thread -- frames with their timing and ground truth,
// propulsion, refused commands, injected dropped frames and a disconnect (safe:
// nothing played while down, the idle time replayed, the session resumes), and a
// server that survives junk (bad CRC, unknown types, oversized headers, a peer
// closing mid-message).

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "control/igtl_connection.hpp"
#include "control/igtl_plane.hpp"
#include "control/igtl_protocol.hpp"
#include "control/igtl_scanner.hpp"
#include "control/igtl_scanner_server.hpp"
#include "control/igtl_types.hpp"
#include "control/navigator_config.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace mrnav::control::igtl {
namespace {

// 0.1 s per frame; records what it was asked to play.
class FakeScanner : public mri::Scanner {
 public:
  mri::AcquiredFrame acquire(const mri::ImagingRequest& request) override {
    mri::AcquiredFrame f;
    VolumeGeometry g;
    g.dims = {8, 6, 1};
    g.spacing_m = {2e-3, 2e-3, 5e-3};
    // The frame lies where the request's encoding says (plane axes, centre), like the emulator's.
    const mri::PlaneAxes ax = mri::plane_axes(request.params.encoding.plane);
    g.direction << ax.read, ax.phase, ax.slice;
    g.origin_m = Eigen::Vector3d(0.01, 0.02, -0.03) + request.params.encoding.center_m;
    requests.push_back(request);
    f.image = Volume<float>(g, static_cast<float>(frames));
    f.index = frames++;
    f.start_s = clock_s;
    clock_s += 0.1;
    f.end_s = f.arrival_s = clock_s;
    f.k_center_s = f.start_s + 0.05;
    f.repetition_s = 0.01;
    lobes.push_back(request.propulsion_per_tr ? request.propulsion_per_tr->peak_T_per_m() : Eigen::Vector3d::Zero());
    return f;
  }
  void apply(const mri::GradientWaveform& w) override {
    applied.push_back(w);
    clock_s += w.duration_s();
  }
  double time_s() const override { return clock_s; }
  double clock_s = 0.0;
  std::size_t frames = 0;
  std::vector<Eigen::Vector3d> lobes;
  std::vector<mri::GradientWaveform> applied;
  std::vector<mri::ImagingRequest> requests;
};

struct Served {
  FakeScanner scanner;
  std::unique_ptr<ScannerServer> server;
  std::atomic<bool> running{true};
  std::thread thread;
  explicit Served(ServerFaults faults = {}) {
    ScannerServerOptions o;
    o.port = 0;
    o.faults = faults;
    o.idle_timeout_s = 20.0;
    server = std::make_unique<ScannerServer>(scanner, NavigatorConfig::default_imaging(), o,
                                             [] { return std::vector<Eigen::Vector3d>{{0.001, 0.002, 0.003}}; },
                                             [] { return json::Json{{"frames", "all"}}; });
    thread = std::thread([this] { server->serve([this] { return running.load(); }); });
  }
  ~Served() {
    running = false;
    thread.join();
  }
  IgtlScannerOptions client() const {
    IgtlScannerOptions o;
    o.port = server->port();
    o.backoff_initial_s = 0.02;
    o.connect_attempts_per_call = 2;
    return o;
  }
};

TEST(IgtlLink, FramesTimingTruthAndPropulsionRoundTrip) {
  Served s;
  IgtlScanner scanner(s.client(), NavigatorConfig::default_imaging());
  mri::ImagingRequest r = NavigatorConfig::default_imaging();
  r.propulsion_per_tr = mri::GradientWaveform::trapezoid({0.01, 0.0, -0.005}, 0.001, 0.004);
  const mri::AcquiredFrame f = scanner.acquire(r);
  EXPECT_EQ(f.index, 0u);
  EXPECT_DOUBLE_EQ(f.k_center_s, 0.05);
  EXPECT_DOUBLE_EQ(scanner.time_s(), 0.1);
  EXPECT_EQ(f.image.dims(), (std::array<std::size_t, 3>{8, 6, 1}));
  EXPECT_TRUE(f.image.geometry().origin_m.isApprox(Eigen::Vector3d(0.01, 0.02, -0.03), 1e-6));
  ASSERT_EQ(scanner.ground_truth().size(), 1u);
  EXPECT_TRUE(scanner.ground_truth()[0].isApprox(Eigen::Vector3d(0.001, 0.002, 0.003), 1e-5));
  scanner.apply(mri::GradientWaveform::trapezoid({0.0, 0.02, 0.0}, 0.002, 0.2));
  EXPECT_NEAR(scanner.time_s(), 0.304, 1e-9);
  scanner.publish({{0.0, 0.0, 0.01}}, {{0.0, 0.0, 0.0}});
  scanner.send_duty_cycle(0.4);
  EXPECT_EQ(scanner.stop(), (json::Json{{"frames", "all"}}));
  ASSERT_EQ(s.scanner.lobes.size(), 1u);
  EXPECT_TRUE(s.scanner.lobes[0].isApprox(Eigen::Vector3d(0.01, 0.0, -0.005), 1e-9));
  ASSERT_EQ(s.scanner.applied.size(), 1u);
  EXPECT_TRUE(s.scanner.applied[0].peak_T_per_m().isApprox(Eigen::Vector3d(0.0, 0.02, 0.0), 1e-9));
  EXPECT_EQ(s.server->received().at("POINT Capsule"), 1u);
  EXPECT_EQ(s.server->received().at("TRAJ Track"), 1u);
  EXPECT_EQ(s.server->received().at("STRING DUTY_CYCLE"), 1u);
}

// Issue 25: 200 idle connections (backlog 4, one client at a time) once kept every real client
// out until each idle one timed out; now the client that speaks is served while they wait.
TEST(IgtlLink, IdleConnectionsDoNotLockOutTheClient) {
  Served s;
  std::vector<Connection> idle;
  for (int i = 0; i < 200; ++i) idle.push_back(Connection::connect("127.0.0.1", s.server->port(), 1.0));
  IgtlScanner scanner(s.client(), NavigatorConfig::default_imaging());
  EXPECT_EQ(scanner.acquire(NavigatorConfig::default_imaging()).index, 0u);
  EXPECT_EQ(scanner.stop(), (json::Json{{"frames", "all"}}));
  EXPECT_GE(s.server->silent_closed(), 200u - ScannerServerOptions{}.waiting.max_waiting);
}

TEST(IgtlLink, NoScannerIsUnavailable) {
  int port = 0;
  { Listener l("127.0.0.1", 0); port = l.port(); }  // a port nobody listens on any more
  IgtlScannerOptions o;
  o.port = port;
  o.backoff_initial_s = 0.01;
  try {
    IgtlScanner s(o, NavigatorConfig::default_imaging());
    FAIL() << "connected to nothing";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
  }
}

TEST(IgtlLink, DroppedFrameThrowsAndTheLinkStays) {
  ServerFaults f;
  f.drop_every = 2;
  Served s(f);
  IgtlScanner scanner(s.client(), NavigatorConfig::default_imaging());
  scanner.acquire(NavigatorConfig::default_imaging());
  EXPECT_THROW(scanner.acquire(NavigatorConfig::default_imaging()), Error);
  EXPECT_TRUE(scanner.connected());
  EXPECT_DOUBLE_EQ(scanner.time_s(), 0.2);  // the dropped frame was still acquired: the time passed
  EXPECT_EQ(scanner.acquire(NavigatorConfig::default_imaging()).index, 2u);
}

TEST(IgtlLink, DisconnectIsSafeAndResumes) {
  ServerFaults f;
  f.disconnect_at_s = 0.15;
  f.disconnect_for_s = 0.5;
  Served s(f);
  IgtlScanner scanner(s.client(), NavigatorConfig::default_imaging());
  scanner.acquire(NavigatorConfig::default_imaging());
  scanner.acquire(NavigatorConfig::default_imaging());  // clock 0.2: the next command hits the outage
  mri::ImagingRequest pushed = NavigatorConfig::default_imaging();
  pushed.propulsion_per_tr = mri::GradientWaveform::trapezoid({0.02, 0.0, 0.0}, 0.001, 0.004);
  EXPECT_THROW(scanner.acquire(pushed), Error);
  EXPECT_FALSE(scanner.connected());
  // While down: apply never throws and plays nothing; the client's clock moves on.
  scanner.apply(mri::GradientWaveform::trapezoid({0.02, 0.0, 0.0}, 0.001, 0.098));
  EXPECT_NEAR(scanner.time_s(), 0.3, 1e-9);
  const std::size_t applied_before = s.scanner.applied.size();
  // Reconnect (with back-off, after the outage): the idle 0.1 s is replayed as zero propulsion first.
  std::optional<mri::AcquiredFrame> frame;
  for (int i = 0; i < 40 && !frame; ++i) {
    try {
      frame = scanner.acquire(NavigatorConfig::default_imaging());
    } catch (const Error&) {
    }
  }
  ASSERT_TRUE(frame);
  ASSERT_GT(s.scanner.applied.size(), applied_before);
  EXPECT_TRUE(s.scanner.applied[applied_before].peak_T_per_m().isZero());
  EXPECT_NEAR(s.scanner.applied[applied_before].duration_s(), 0.1, 1e-9);
  EXPECT_EQ(s.scanner.lobes.size(), 3u);  // the propelled frame was never played
  EXPECT_NEAR(scanner.time_s(), 0.4, 1e-9);
  bool disconnected = false, reconnected = false;
  for (const LinkEvent& e : scanner.link_events()) {
    disconnected = disconnected || e.kind == "disconnected";
    reconnected = reconnected || (e.kind == "connected" && e.detail.find("reconnected") != std::string::npos);
  }
  EXPECT_TRUE(disconnected);
  EXPECT_TRUE(reconnected);
}

TEST(IgtlLink, ServerSurvivesJunkAndRefusesBadCommands) {
  Served s;
  {
    Connection raw = Connection::connect("127.0.0.1", s.server->port(), 1.0);
    auto bad_crc = encode_message("STRING", "ACQUIRE", encode_string("{}"));
    bad_crc.back() ^= 0xff;
    raw.send(bad_crc, 1.0);
    raw.send(encode_message("NONSENSE", "x", std::vector<std::uint8_t>(10, 1)), 1.0);
    for (int i = 0; i < 200; ++i) raw.send(encode_message("POINT", "Capsule", encode_points({PointElement{}})), 1.0);  // a flood
    raw.send(encode_message("STRING", "FLY", encode_string(R"({"id": 5})")), 1.0);
    raw.send(encode_message("STRING", "PROPULSION", encode_string(R"({"id": 6, "time_ms": [1], "gradient_mT_per_m": [[0,0,0]]})")), 1.0);
    raw.send(encode_message("STRING", "ACQUIRE", encode_string("not json")), 1.0);
    for (int expect_id : {5, 6, -1}) {
      const std::optional<Message> m = raw.receive(5.0, Limits{});
      ASSERT_TRUE(m);
      const json::Json ack = json::Json::parse(decode_string(*m));
      EXPECT_FALSE(ack["ok"].get<bool>()) << ack.dump();
      if (expect_id >= 0) {
        EXPECT_EQ(ack["id"], expect_id);
      }
    }
    // A header announcing 2^40 bytes: the server drops the connection without allocating it.
    Header h;
    h.type = "IMAGE";
    h.device = "x";
    h.body_size = 1ull << 40;
    const auto head = encode_header(h);
    raw.send(std::vector<std::uint8_t>(head.begin(), head.end()), 1.0);
    EXPECT_THROW(raw.receive(5.0, Limits{}), Error);
  }
  {  // A peer that closes in the middle of a message.
    Connection raw = Connection::connect("127.0.0.1", s.server->port(), 1.0);
    auto m = encode_message("STRING", "ACQUIRE", encode_string("{}"));
    m.resize(m.size() - 3);
    raw.send(m, 1.0);
  }
  // Still serving.
  IgtlScanner scanner(s.client(), NavigatorConfig::default_imaging());
  EXPECT_EQ(scanner.acquire(NavigatorConfig::default_imaging()).index, 0u);
  EXPECT_GE(s.server->dropped().at("bad message"), 2u);
  EXPECT_EQ(s.server->dropped().at("unknown type NONSENSE"), 1u);
  EXPECT_EQ(s.server->received().at("POINT Capsule"), 200u);
}

// A PLANE_0 sent before an ACQUIRE (IgtlScanner::set_scan_plane) moves that frame: the scanner is
// asked for the snapped plane at the sent centre (through RAS mm on the wire and back), and the IMAGE
// carries the moved geometry back to the client.
TEST(IgtlPlane, Plane0MovesTheNextFrame) {
  Served s;
  const mri::ImagingRequest prescribed = NavigatorConfig::default_imaging();  // coronal, centre 0
  IgtlScanner scanner(s.client(), prescribed);
  const mri::AcquiredFrame before = scanner.acquire(prescribed);
  mri::Encoding moved = prescribed.params.encoding;
  moved.plane = mri::Plane::kAxial;
  moved.center_m = {0.04, -0.02, 0.015};
  scanner.set_scan_plane(plane_pose(moved));
  const mri::AcquiredFrame after = scanner.acquire(prescribed);
  ASSERT_EQ(s.scanner.requests.size(), 2u);
  EXPECT_EQ(s.scanner.requests[0].params.encoding.plane, mri::Plane::kCoronal);
  EXPECT_TRUE(s.scanner.requests[0].params.encoding.center_m.isZero());
  EXPECT_EQ(s.scanner.requests[1].params.encoding.plane, mri::Plane::kAxial);
  // float32 mm on the wire: 1e-7 relative of 40 mm is 4 nm; 1e-8 m is well above that.
  EXPECT_LT((s.scanner.requests[1].params.encoding.center_m - moved.center_m).norm(), 1e-8);
  EXPECT_LT((after.image.geometry().origin_m - before.image.geometry().origin_m - moved.center_m).norm(), 1e-7);
  EXPECT_TRUE(after.image.geometry().direction.isApprox(Eigen::Matrix3d::Identity(), 1e-6)) << "axial axes x, y, z";
  // The rest of the request is the prescription's.
  EXPECT_EQ(s.scanner.requests[1].params.encoding.matrix, prescribed.params.encoding.matrix);
  EXPECT_EQ(scanner.planes_sent(), 1u);
  EXPECT_EQ(s.server->received().at("TRANSFORM PLANE_0"), 1u);
  // Cleared on the client: no PLANE_0 is sent any more, and the scanner keeps the last one it was
  // given until a START (a new session; an IgtlScanner sends START only on (re)connecting).
  scanner.set_scan_plane(std::nullopt);
  scanner.acquire(prescribed);
  EXPECT_EQ(s.scanner.requests[2].params.encoding.plane, mri::Plane::kAxial);
}

// Raw commands: ACQUIRE {"plane": n}, refused planes (counted, the previous plane kept), START clearing.
struct RawClient {
  Connection link;
  int id = 100;
  explicit RawClient(int port) : link(Connection::connect("127.0.0.1", port, 1.0)) {}
  void plane(std::size_t n, const Pose& p) { link.send(encode_message("TRANSFORM", plane_device(n), encode_transform(p)), 1.0); }
  // Sends the command and returns its ACK (and the frame's geometry when one came).
  json::Json command(const std::string& name, json::Json body, std::optional<VolumeGeometry>* frame = nullptr) {
    body["id"] = ++id;
    link.send(encode_message("STRING", name, encode_string(body.dump())), 1.0);
    for (int i = 0; i < 10; ++i) {
      const std::optional<Message> m = link.receive(5.0, Limits{});
      if (!m) break;
      if (m->header.type == "IMAGE" && frame) *frame = decode_image(*m).geometry();
      if (m->header.type == "STRING" && m->header.device == "ACK") return json::Json::parse(decode_string(*m));
    }
    ADD_FAILURE() << "no ACK for " << name;
    return {};
  }
};

Pose pose_of(mri::Plane plane, const Eigen::Vector3d& center_m) {
  mri::Encoding e;
  e.plane = plane;
  e.center_m = center_m;
  return plane_pose(e);
}

TEST(IgtlPlane, AcquireNamesItsPlaneAndBadPlanesAreRefusedAndCounted) {
  Served s;
  RawClient c(s.server->port());
  ASSERT_TRUE(c.command("START", {{"imaging", imaging_request_to_json(NavigatorConfig::default_imaging())}})["ok"].get<bool>());
  c.plane(0, pose_of(mri::Plane::kCoronal, {0.0, -0.01, 0.0}));
  c.plane(1, pose_of(mri::Plane::kSagittal, {0.02, 0.0, 0.0}));
  c.plane(2, pose_of(mri::Plane::kAxial, {0.0, 0.0, -0.03}));
  std::optional<VolumeGeometry> g;
  json::Json ack = c.command("ACQUIRE", {{"propulsion_per_tr", nullptr}}, &g);  // PLANE_0 unless named
  EXPECT_TRUE(ack["ok"].get<bool>()) << ack.dump();
  EXPECT_EQ(ack["plane"], 0);
  ack = c.command("ACQUIRE", {{"propulsion_per_tr", nullptr}, {"plane", 1}}, &g);
  EXPECT_EQ(ack["plane"], 1);
  ack = c.command("ACQUIRE", {{"propulsion_per_tr", nullptr}, {"plane", 2}}, &g);
  ASSERT_EQ(s.scanner.requests.size(), 3u);
  EXPECT_EQ(s.scanner.requests[0].params.encoding.plane, mri::Plane::kCoronal);
  EXPECT_EQ(s.scanner.requests[1].params.encoding.plane, mri::Plane::kSagittal);
  EXPECT_EQ(s.scanner.requests[2].params.encoding.plane, mri::Plane::kAxial);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->origin_m.z(), -0.03 - 0.03, 1e-7) << "the fake's origin offset plus PLANE_2's centre";

  // Refused: each one counted by reason, PLANE_0 stays where it was.
  Pose oblique = pose_of(mri::Plane::kCoronal, {0.05, 0.0, 0.0});
  oblique.rotation = Eigen::AngleAxisd(units::deg_to_rad(5.0), Eigen::Vector3d::UnitZ()).toRotationMatrix() * oblique.rotation;
  c.plane(0, oblique);
  Pose scaled = pose_of(mri::Plane::kCoronal, {0.05, 0.0, 0.0});
  scaled.rotation *= 1.05;
  c.plane(0, scaled);
  c.plane(0, pose_of(mri::Plane::kCoronal, {0.0, 0.4, 0.0}));  // 40 cm off the isocentre
  Pose nan = pose_of(mri::Plane::kCoronal, {0.05, 0.0, 0.0});
  nan.translation_m.x() = std::numeric_limits<double>::quiet_NaN();
  c.plane(0, nan);
  c.link.send(encode_message("TRANSFORM", "PLANE_0", std::vector<std::uint8_t>(40, 0)), 1.0);  // 40 bytes, not 48
  c.plane(3, pose_of(mri::Plane::kCoronal, {0.05, 0.0, 0.0}));  // not a scan plane: an ordinary TRANSFORM, counted
  ack = c.command("ACQUIRE", {{"propulsion_per_tr", nullptr}}, &g);
  EXPECT_TRUE(ack["ok"].get<bool>()) << ack.dump();
  EXPECT_EQ(s.scanner.requests.back().params.encoding.plane, mri::Plane::kCoronal);
  EXPECT_LT((s.scanner.requests.back().params.encoding.center_m - Eigen::Vector3d(0.0, -0.01, 0.0)).norm(), 1e-8);
  const auto& dropped = s.server->dropped();
  for (const char* reason : {"TRANSFORM PLANE_0: oblique", "TRANSFORM PLANE_0: not orthonormal", "TRANSFORM PLANE_0: outside the field of view",
                             "TRANSFORM PLANE_0: not finite", "TRANSFORM PLANE_0: bad size"}) {
    ASSERT_TRUE(dropped.count(reason)) << reason;
    EXPECT_EQ(dropped.at(reason), 1u) << reason;
  }
  EXPECT_EQ(s.server->received().at("TRANSFORM PLANE_0"), 1u);
  EXPECT_EQ(s.server->received().at("TRANSFORM PLANE_3"), 1u);

  // A plane index out of range or never set is a refused ACQUIRE; nothing is imaged.
  const std::size_t frames = s.scanner.requests.size();
  for (const json::Json& bad : {json::Json(3), json::Json(-1), json::Json("0"), json::Json(0.5)}) {
    ack = c.command("ACQUIRE", {{"propulsion_per_tr", nullptr}, {"plane", bad}});
    EXPECT_FALSE(ack["ok"].get<bool>()) << bad.dump();
  }
  // START begins a new session at its own prescription: the planes are cleared.
  ASSERT_TRUE(c.command("START", {{"imaging", imaging_request_to_json(NavigatorConfig::default_imaging())}})["ok"].get<bool>());
  ack = c.command("ACQUIRE", {{"propulsion_per_tr", nullptr}, {"plane", 1}});
  EXPECT_FALSE(ack["ok"].get<bool>());
  EXPECT_NE(ack["error"].get<std::string>().find("PLANE_1 has not been set"), std::string::npos) << ack.dump();
  EXPECT_EQ(s.scanner.requests.size(), frames);
  ack = c.command("ACQUIRE", {{"propulsion_per_tr", nullptr}});
  EXPECT_FALSE(ack.contains("plane"));
  EXPECT_TRUE(s.scanner.requests.back().params.encoding.center_m.isZero());
}

TEST(IgtlUrl, ParsesAndRefuses) {
  EXPECT_EQ(parse_igtl_url("igtl://localhost:18944", "--scanner"), (std::pair<std::string, int>{"localhost", 18944}));
  EXPECT_EQ(parse_igtl_url("igtl://[::1]:5", "--scanner"), (std::pair<std::string, int>{"::1", 5}));
  for (const char* bad : {"tcp://a:1", "igtl://a", "igtl://:5", "igtl://a:0", "igtl://a:70000", "igtl://a:x"})
    EXPECT_THROW(parse_igtl_url(bad, "--scanner"), Error) << bad;
}

TEST(IgtlProtocol, WaveformJsonRoundTripAndRefusals) {
  const mri::GradientWaveform w = mri::GradientWaveform::trapezoid({0.01, -0.02, 0.0}, 0.001, 0.003);
  const mri::GradientWaveform back = waveform_from_json(waveform_to_json(w), "w");
  ASSERT_EQ(back.time_s.size(), w.time_s.size());
  for (std::size_t i = 0; i < w.time_s.size(); ++i) {
    EXPECT_NEAR(back.time_s[i], w.time_s[i], 1e-15);
    EXPECT_TRUE(back.gradient_T_per_m[i].isApprox(w.gradient_T_per_m[i], 1e-12) || w.gradient_T_per_m[i].isZero());
  }
  const mri::GradientWaveform t = waveform_from_json(json::Json::parse(R"({"gradient_mT_per_m": [1, 2, 3], "duration_ms": 10, "ramp_ms": 1})"), "w");
  EXPECT_NEAR(t.duration_s(), 0.010, 1e-12);
  EXPECT_TRUE(t.peak_T_per_m().isApprox(Eigen::Vector3d(1e-3, 2e-3, 3e-3)));
  for (const char* bad : {R"({"time_ms": [0, 2, 1], "gradient_mT_per_m": [[0,0,0],[0,0,0],[0,0,0]]})",
                          R"({"time_ms": [0], "gradient_mT_per_m": [[0,0]]})", R"({"duration_ms": -1, "gradient_mT_per_m": [0,0,0]})",
                          R"({"duration_ms": 1, "ramp_ms": 1, "gradient_mT_per_m": [0,0,0]})", R"({"time_ms": [0], "gradient_mT_per_m": [[0,0,0]], "x": 1})"})
    EXPECT_THROW(waveform_from_json(json::Json::parse(bad), "w"), Error) << bad;
}

}  // namespace
}  // namespace mrnav::control::igtl

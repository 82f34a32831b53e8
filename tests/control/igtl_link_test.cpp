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
#include "control/igtl_protocol.hpp"
#include "control/igtl_scanner.hpp"
#include "control/igtl_scanner_server.hpp"
#include "control/igtl_types.hpp"
#include "control/navigator_config.hpp"
#include "core/error.hpp"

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
    g.origin_m = {0.01, 0.02, -0.03};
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

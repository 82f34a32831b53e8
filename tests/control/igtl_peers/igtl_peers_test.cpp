// mrnav's OpenIGTLink stack against real peers (issue 7): the example programs of Debian's
// openigtlink-examples, built from their shipped sources by this folder's CMakeLists.txt and
// run on loopback. ImagerClient, TrackerClient and PointClient send into mrnav's Listener /
// Connection / decoders; mrnav's client sends to ReceiveServer (the test reads what it prints)
// and round-trips strings through StringEchoServer. Every wait has a timeout and every peer is
// killed at the end of its test, so a peer that misbehaves fails the test instead of hanging it.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "control/igtl_connection.hpp"
#include "control/igtl_types.hpp"
#include "core/error.hpp"
#include "tests/testing/test_paths.hpp"

#if !defined(MRNAV_IGTL_PEERS_ABSENT)
#include <igtlMath.h>
#endif

namespace mrnav::control::igtl {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

#if defined(MRNAV_IGTL_PEERS_ABSENT)
#define MRNAV_REQUIRE_IGTL_PEERS() GTEST_SKIP() << MRNAV_IGTL_PEERS_ABSENT
#else
#define MRNAV_REQUIRE_IGTL_PEERS() static_cast<void>(0)
#endif

// A peer program with stdout and stderr in one file; killed (SIGKILL) and reaped when it goes.
class Peer {
 public:
  Peer(const std::string& program, const std::vector<std::string>& args, const std::string& name)
      : log_(mrnav::testing::scratch_dir() / ("igtl_peer_" + name + "_" + std::to_string(::getpid()) + ".log")) {
    std::vector<std::string> argv_text{program};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      std::vector<char*> argv;
      for (std::string& a : argv_text) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(program.c_str(), argv.data());
      ::_exit(127);
    }
  }
  ~Peer() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    std::error_code ec;
    fs::remove(log_, ec);
  }
  Peer(const Peer&) = delete;
  Peer& operator=(const Peer&) = delete;

  bool started() const { return pid_ > 0; }
  std::string output() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  // Waits until the output holds `text` (true) or timeout_s passed (false).
  bool wait_for_output(const std::string& text, double timeout_s) const {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < end) {
      if (output().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return output().find(text) != std::string::npos;
  }
  // The exit status, or -1 when it still runs after timeout_s.
  int wait_exit(double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (true) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (Clock::now() >= end) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

 private:
  fs::path log_;
  pid_t pid_ = -1;
  bool exited_ = false;
};

#if !defined(MRNAV_IGTL_PEERS_ABSENT)
const std::string kImagerClient = MRNAV_IGTL_PEER_ImagerClient;
const std::string kReceiveServer = MRNAV_IGTL_PEER_ReceiveServer;
const std::string kStringEchoServer = MRNAV_IGTL_PEER_StringEchoServer;
const std::string kTrackerClient = MRNAV_IGTL_PEER_TrackerClient;
const std::string kPointClient = MRNAV_IGTL_PEER_PointClient;
const fs::path kExampleImages = MRNAV_IGTL_EXAMPLE_IMAGES;
#endif

// A port free on loopback right now, for a peer server that takes only a port number.
int free_port() {
  Listener probe("127.0.0.1", 0);
  return probe.port();
}

// Connects to a peer server that is still starting: retries refused connections for timeout_s.
Connection connect_when_up(int port, double timeout_s) {
  const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    try {
      return Connection::connect("127.0.0.1", port, 1.0);
    } catch (const Error& e) {
      if (Clock::now() >= end) throw;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
}

std::vector<std::uint8_t> read_file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The peers write float32 mm; mrnav hands out double metres. 1e-6 m is a thousandth of the
// smallest step the peers use, and above float32 rounding of their values (< 100 mm: 1e-5 mm).
constexpr double kTolM = 1e-6;

TEST(IgtlPeers, ImagerClientImagesDecodeWithGeometryAndPixels) {
  MRNAV_REQUIRE_IGTL_PEERS();
#if !defined(MRNAV_IGTL_PEERS_ABSENT)
  Listener server("127.0.0.1", 0);
  // 200 frames/s: its 100 images in about half a second.
  Peer imager(kImagerClient, {"127.0.0.1", std::to_string(server.port()), "200", kExampleImages.string()}, "imager");
  ASSERT_TRUE(imager.started());
  std::optional<Connection> link = server.accept(5.0);
  ASSERT_TRUE(link) << "ImagerClient did not connect: " << imager.output();
  std::vector<std::vector<std::uint8_t>> raw;
  for (int i = 1; i <= 5; ++i) raw.push_back(read_file_bytes(kExampleImages / ("igtlTestImage" + std::to_string(i) + ".raw")));
  for (int i = 0; i < 100; ++i) {
    std::optional<Message> m = link->receive(5.0, Limits{});
    ASSERT_TRUE(m) << "image " << i << " did not arrive";
    EXPECT_EQ(m->header.type, "IMAGE");
    EXPECT_EQ(m->header.device, "ImagerClient");
    const Volume<float> image = decode_image(*m);
    const VolumeGeometry& g = image.geometry();
    ASSERT_EQ(g.dims, (std::array<std::size_t, 3>{256, 256, 1}));
    // ImagerClient: spacing (1, 1, 5) mm; axes RAS x, -y, z, i.e. LPS -x, +y, z; centre at RAS 0.
    EXPECT_NEAR(g.spacing_m[0], 1e-3, kTolM);
    EXPECT_NEAR(g.spacing_m[1], 1e-3, kTolM);
    EXPECT_NEAR(g.spacing_m[2], 5e-3, kTolM);
    EXPECT_TRUE(g.direction.isApprox(Eigen::Vector3d(-1.0, 1.0, 1.0).asDiagonal().toDenseMatrix(), 1e-9)) << g.direction;
    // The first voxel's centre is 127.5 voxels from the image's centre along each in-plane axis.
    EXPECT_NEAR(g.origin_m.x(), 0.1275, kTolM);
    EXPECT_NEAR(g.origin_m.y(), -0.1275, kTolM);
    EXPECT_NEAR(g.origin_m.z(), 0.0, kTolM);
    // Image i is igtlTestImage(i % 5 + 1).raw, uint8: every voxel equal.
    const std::vector<std::uint8_t>& want = raw[static_cast<std::size_t>(i % 5)];
    ASSERT_EQ(want.size(), image.voxels().size());
    std::size_t mismatches = 0;
    for (std::size_t v = 0; v < want.size(); ++v) mismatches += image.voxels()[v] != static_cast<float>(want[v]);
    EXPECT_EQ(mismatches, 0u) << "image " << i;
  }
  // Then it closes: nothing more crossed.
  try {
    const std::optional<Message> extra = link->receive(5.0, Limits{});
    ADD_FAILURE() << "a 101st message" << (extra ? " of type " + extra->header.type : std::string(" (timeout)"));
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable) << e.what();
  }
  EXPECT_EQ(imager.wait_exit(5.0), 0);
#endif
}

TEST(IgtlPeers, TrackerClientTransformsDecodeInLps) {
  MRNAV_REQUIRE_IGTL_PEERS();
#if !defined(MRNAV_IGTL_PEERS_ABSENT)
  Listener server("127.0.0.1", 0);
  Peer tracker(kTrackerClient, {"127.0.0.1", std::to_string(server.port()), "100"}, "tracker");
  std::optional<Connection> link = server.accept(5.0);
  ASSERT_TRUE(link) << "TrackerClient did not connect: " << tracker.output();
  // TrackerClient's GetRandomTestMatrix, step by step in float as it computes it.
  float phi = 0.0f, theta = 0.0f;
  for (int k = 0; k < 10; ++k) {
    float position[3] = {50.0f * std::cos(phi), 50.0f * std::sin(phi), 50.0f * std::cos(phi)};
    float orientation[4] = {0.0f, 0.6666666666f * std::cos(theta), 0.577350269189626f, 0.6666666666f * std::sin(theta)};
    phi += 0.2f;
    theta += 0.1f;
    ::igtl::Matrix4x4 ras;
    ::igtl::QuaternionToMatrix(orientation, ras);

    std::optional<Message> m = link->receive(5.0, Limits{});
    ASSERT_TRUE(m) << "transform " << k << " did not arrive";
    EXPECT_EQ(m->header.type, "TRANSFORM");
    EXPECT_EQ(m->header.device, "Tracker");
    const Pose p = decode_transform(*m);
    const Eigen::Vector3d want_lps_m = flip_ras_lps(Eigen::Vector3d(position[0], position[1], position[2])) / 1e3;
    EXPECT_NEAR((p.translation_m - want_lps_m).norm(), 0.0, kTolM) << "transform " << k;
    Eigen::Matrix3d want_ras;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) want_ras(r, c) = ras[r][c];
    // float32 on the wire: entries agree to float rounding (|entry| <= 1, so 1e-6 is a few ulps).
    EXPECT_LT((p.rotation - flip_ras_lps(want_ras)).cwiseAbs().maxCoeff(), 1e-6) << "transform " << k;
  }
#endif
}

TEST(IgtlPeers, PointClientPointsDecode) {
  MRNAV_REQUIRE_IGTL_PEERS();
#if !defined(MRNAV_IGTL_PEERS_ABSENT)
  Listener server("127.0.0.1", 0);
  Peer client(kPointClient, {"127.0.0.1", std::to_string(server.port())}, "point");  // its usage names an fps it does not take
  std::optional<Connection> link = server.accept(5.0);
  ASSERT_TRUE(link) << "PointClient did not connect: " << client.output();
  std::optional<Message> m = link->receive(5.0, Limits{});
  ASSERT_TRUE(m);
  EXPECT_EQ(m->header.device, "PointSender");
  const std::vector<PointElement> points = decode_points(*m);
  ASSERT_EQ(points.size(), 3u);
  const std::array<std::array<std::uint8_t, 4>, 3> rgba{{{255, 0, 0, 255}, {0, 255, 0, 255}, {0, 0, 255, 255}}};
  for (std::size_t i = 0; i < 3; ++i) {
    const double d = static_cast<double>(i);
    EXPECT_EQ(points[i].name, "POINT_" + std::to_string(i));
    EXPECT_EQ(points[i].group, "GROUP_0");
    EXPECT_EQ(points[i].owner, "IMAGE_0");
    EXPECT_EQ(points[i].rgba, rgba[i]);
    // RAS (10, 20, 30) + 30 i mm -> LPS metres.
    const Eigen::Vector3d want(-(10.0 + 30.0 * d) / 1e3, -(20.0 + 30.0 * d) / 1e3, (30.0 + 30.0 * d) / 1e3);
    EXPECT_NEAR((points[i].position_m - want).norm(), 0.0, kTolM) << points[i].name;
    // The library names the field "radius" (SetRadius(15 + 30 i)); the protocol's layout calls it diameter.
    EXPECT_NEAR(points[i].diameter_m, (15.0 + 30.0 * d) / 1e3, kTolM);
  }
  EXPECT_EQ(client.wait_exit(5.0), 0);
#endif
}

TEST(IgtlPeers, ReceiveServerPrintsWhatMrnavSent) {
  MRNAV_REQUIRE_IGTL_PEERS();
#if !defined(MRNAV_IGTL_PEERS_ABSENT)
  const int port = free_port();
  Peer receiver(kReceiveServer, {std::to_string(port)}, "receive");
  Connection link = connect_when_up(port, 5.0);
  const double now = wall_clock_s();
  // A quarter turn about z and (10, 20, 30) mm LPS: RAS (-10, -20, 30) mm, the same rotation matrix.
  Pose pose;
  pose.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  pose.translation_m = {0.010, 0.020, 0.030};
  link.send(encode_message("TRANSFORM", "Capsule", encode_transform(pose), now), 5.0);
  PointElement capsule;
  capsule.name = "capsule";
  capsule.position_m = {0.001, -0.002, 0.003};
  capsule.diameter_m = 0.004;
  capsule.owner = "mrnav";
  link.send(encode_message("POINT", "Capsule", encode_points({capsule}), now), 5.0);
  TrajectoryElement track;
  track.name = "leg_0";
  track.entry_m = {0.001, 0.002, 0.003};
  track.target_m = {-0.004, 0.005, -0.006};
  track.radius_m = 0.0005;
  link.send(encode_message("TRAJ", "Track", encode_trajectory({track}), now), 5.0);
  link.send(encode_message("STRING", "Status", encode_string("navigate: lap 1 of 3"), now), 5.0);

  ASSERT_TRUE(receiver.wait_for_output("String: navigate: lap 1 of 3", 5.0)) << receiver.output();
  const std::string out = receiver.output();
  // Each block is printed only after the library's CRC check passed.
  EXPECT_NE(out.find("Receiving TRANSFORM data type.\n=============\n0, -1, 0, -10\n1, 0, 0, -20\n0, 0, 1, 30\n0, 0, 0, 1\n"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find(" Name      : capsule\n GroupName : Capsule\n RGBA      : ( 255, 0, 0, 255 )\n"
                     " Position  : ( -1.000000, 2.000000, 3.000000 )\n Radius    : 4.000000\n Owner     : mrnav\n"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find(" Name      : leg_0\n GroupName : Track\n RGBA      : ( 0, 255, 0, 255 )\n"
                     " Entry Pt  : ( -1.000000, -2.000000, 3.000000 )\n Target Pt : ( 4.000000, -5.000000, -6.000000 )\n"
                     " Radius    : 0.500000\n Owner     : \n"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("Encoding: 106; String: navigate: lap 1 of 3\n"), std::string::npos) << out;
#endif
}

TEST(IgtlPeers, StringEchoServerRoundTrip) {
  MRNAV_REQUIRE_IGTL_PEERS();
#if !defined(MRNAV_IGTL_PEERS_ABSENT)
  const int port = free_port();
  Peer echo(kStringEchoServer, {std::to_string(port)}, "echo");
  Connection link = connect_when_up(port, 5.0);
  const std::vector<std::string> texts{"ACQUIRE", R"({"command":"PROPULSION","gradient_mT_per_m":[12.5,-3,0],"duration_s":0.05})",
                                       std::string(4000, 'x') + " end"};
  for (const std::string& text : texts) {
    link.send(encode_message("STRING", "mrnav", encode_string(text), wall_clock_s()), 5.0);
    std::optional<Message> m = link.receive(5.0, Limits{});
    ASSERT_TRUE(m) << "no echo of " << text.substr(0, 40) << ": " << echo.output();
    EXPECT_EQ(m->header.type, "STRING");
    EXPECT_EQ(m->header.device, "StringEchoServer");
    EXPECT_EQ(decode_string(*m), text);
  }
  EXPECT_TRUE(echo.wait_for_output("Echoing: ACQUIRE\n", 5.0)) << echo.output();
#endif
}

}  // namespace
}  // namespace mrnav::control::igtl

// Command-to-image latency over loopback (issue 7): IgtlScanner sends ACQUIRE, the
// scanner emulator's server (control::igtl::ScannerServer, as in `mrnav scanner-emulator`)
// answers with FrameTiming, a 256x256 float IMAGE, GroundTruth and the ACK -- against a
// raw TCP ping-pong of exactly the same bytes in the same run (the issue names no peer
// program; Debian's OpenIGTLink has no such benchmark). The scanner behind the server hands
// out a ready frame, so imaging time is excluded: what is left is mrnav's encoding, framing,
// CRC-64, JSON and decoding beyond what the kernel needs to move the bytes (the issue's
// "under 10 ms beyond localisation time"). Also the sustained frames per second.
//   igtl_roundtrip_bench [ROUND_TRIPS]   (default 400, after 20 warm-up round trips)

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

#include "bench/peer_report.hpp"
#include "control/frame_allocator.hpp"
#include "control/igtl_message.hpp"
#include "control/igtl_protocol.hpp"
#include "control/igtl_scanner.hpp"
#include "control/igtl_scanner_server.hpp"
#include "control/igtl_types.hpp"
#include "control/navigator_config.hpp"

namespace {

using Clock = std::chrono::steady_clock;
namespace igtl = mrnav::control::igtl;

mrnav::Volume<float> frame_256() {
  mrnav::VolumeGeometry g;
  g.dims = {256, 256, 1};
  g.spacing_m = {1e-3, 1e-3, 5e-3};
  g.origin_m = {-0.128, -0.128, 0.0};
  mrnav::Volume<float> v(g);
  for (std::size_t i = 0; i < v.voxels().size(); ++i) v.voxels()[i] = static_cast<float>((i * 2654435761u) % 4096u);
  return v;
}

// Imaging takes no time here: the frame is ready.
class ReadyScanner : public mrnav::mri::Scanner {
 public:
  mrnav::mri::AcquiredFrame acquire(const mrnav::mri::ImagingRequest&) override {
    mrnav::mri::AcquiredFrame f;
    f.image = image_;
    f.index = frames_++;
    f.start_s = clock_s_;
    clock_s_ += 0.1;
    f.end_s = f.arrival_s = clock_s_;
    f.k_center_s = f.start_s + 0.05;
    f.repetition_s = 0.005;
    return f;
  }
  void apply(const mrnav::mri::GradientWaveform& w) override { clock_s_ += w.duration_s(); }
  double time_s() const override { return clock_s_; }

 private:
  mrnav::Volume<float> image_ = frame_256();
  double clock_s_ = 0.0;
  std::size_t frames_ = 0;
};

struct Stats {
  double median_ms, p95_ms, mean_ms, per_s;
};

Stats stats_of(std::vector<double> s, double total_s) {
  std::sort(s.begin(), s.end());
  double sum = 0.0;
  for (double v : s) sum += v;
  return {s[s.size() / 2] * 1e3, s[std::min(s.size() - 1, s.size() * 95 / 100)] * 1e3, sum / static_cast<double>(s.size()) * 1e3,
          static_cast<double>(s.size()) / total_s};
}

// ---- mrnav: IgtlScanner <-> ScannerServer ----
Stats run_mrnav(int warmup, int n) {
  ReadyScanner scanner;
  igtl::ScannerServerOptions so;
  so.port = 0;
  const mrnav::mri::ImagingRequest imaging = mrnav::control::NavigatorConfig::default_imaging();
  igtl::ScannerServer server(scanner, imaging, so, [] { return std::vector<Eigen::Vector3d>{{0.001, 0.002, 0.003}}; });
  std::thread serving([&] { server.serve(); });
  std::vector<double> s;
  double total_s = 0.0;
  {
    igtl::IgtlScannerOptions co;
    co.port = server.port();
    igtl::IgtlScanner client(co, imaging);
    for (int i = 0; i < warmup; ++i) client.acquire(imaging);
    const auto t0 = Clock::now();
    for (int i = 0; i < n; ++i) client.acquire(imaging);
    total_s = std::chrono::duration<double>(Clock::now() - t0).count();
    const auto& rt = client.frame_round_trip_s();
    s.assign(rt.end() - n, rt.end());
    client.stop();
  }
  serving.join();
  return stats_of(s, total_s);
}

// ---- peer: the same bytes, raw TCP ----
void write_all(int fd, const std::vector<std::uint8_t>& b) {
  std::size_t done = 0;
  while (done < b.size()) {
    const ssize_t n = ::send(fd, b.data() + done, b.size() - done, MSG_NOSIGNAL);
    if (n <= 0) throw std::runtime_error("raw peer: send failed");
    done += static_cast<std::size_t>(n);
  }
}

void read_all(int fd, std::vector<std::uint8_t>& b) {
  std::size_t done = 0;
  while (done < b.size()) {
    const ssize_t n = ::recv(fd, b.data() + done, b.size() - done, 0);
    if (n <= 0) throw std::runtime_error("raw peer: recv failed");
    done += static_cast<std::size_t>(n);
  }
}

Stats run_raw(int warmup, int n, const std::vector<std::uint8_t>& request, const std::vector<std::uint8_t>& reply) {
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (::bind(listener, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(listener, 1) != 0 ||
      ::getsockname(listener, reinterpret_cast<sockaddr*>(&a), &len) != 0)
    throw std::runtime_error("raw peer: cannot listen");
  const int total = warmup + n;
  std::thread server([&] {
    const int fd = ::accept(listener, nullptr, nullptr);
    const int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);  // as mrnav's connections
    std::vector<std::uint8_t> in(request.size());
    for (int i = 0; i < total; ++i) {
      read_all(fd, in);
      write_all(fd, reply);
    }
    ::close(fd);
  });
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("raw peer: cannot connect");
  std::vector<std::uint8_t> in(reply.size());
  std::vector<double> s;
  double total_s = 0.0;
  for (int i = 0; i < total; ++i) {
    const auto t0 = Clock::now();
    write_all(fd, request);
    read_all(fd, in);
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    if (i >= warmup) {
      s.push_back(dt);
      total_s += dt;
    }
  }
  ::close(fd);
  server.join();
  ::close(listener);
  return stats_of(s, total_s);
}

// The bytes of one round trip as mrnav's protocol puts them on the wire.
void protocol_bytes(std::vector<std::uint8_t>& request, std::vector<std::uint8_t>& reply) {
  const mrnav::mri::ImagingRequest imaging = mrnav::control::NavigatorConfig::default_imaging();
  const double now = igtl::wall_clock_s();
  request = igtl::encode_message("STRING", "ACQUIRE",
                                 igtl::encode_string(mrnav::json::Json({{"id", 12}, {"propulsion_per_tr", nullptr}}).dump()), now);
  ReadyScanner scanner;
  const mrnav::mri::AcquiredFrame f = scanner.acquire(imaging);
  auto append = [&](const std::vector<std::uint8_t>& m) { reply.insert(reply.end(), m.begin(), m.end()); };
  mrnav::json::Json timing = igtl::frame_timing_to_json(f);
  append(igtl::encode_message("STRING", igtl::device::kFrameTiming, igtl::encode_string(timing.dump()), now));
  append(igtl::encode_message("IMAGE", igtl::device::kFrame, igtl::encode_image(f.image), now));
  igtl::PointElement p;
  p.name = "capsule 0";
  p.position_m = {0.001, 0.002, 0.003};
  append(igtl::encode_message("POINT", igtl::device::kGroundTruth, igtl::encode_points({p}), now));
  append(igtl::encode_message(
      "STRING", igtl::device::kAck,
      igtl::encode_string(mrnav::json::Json({{"command", "ACQUIRE"}, {"id", 12}, {"ok", true}, {"time_s", 0.1}, {"frame", 0}}).dump()),
      now));
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::max(10, std::atoi(argv[1])) : 400;
  const int warmup = 20;
  // As navigate and scanner-emulator do; MRNAV_BENCH_DEFAULT_MALLOC=1 leaves glibc's defaults (the figure before).
  if (!std::getenv("MRNAV_BENCH_DEFAULT_MALLOC")) mrnav::control::keep_frame_buffers_on_heap();
  std::vector<std::uint8_t> request, reply;
  protocol_bytes(request, reply);
  std::printf("igtl_roundtrip_bench: %d round trips (after %d warm-up) of ACQUIRE (%zu bytes) -> FrameTiming + IMAGE 256x256 float32 + "
              "GroundTruth + ACK (%zu bytes) on loopback; CPU %s\n",
              n, warmup, request.size(), reply.size(), mrnav::bench::cpu_model().c_str());
  // Interleaved twice, so a machine that is busier in one half of the run does not favour one side.
  Stats m1 = run_mrnav(warmup, n / 2), r1 = run_raw(warmup, n / 2, request, reply);
  Stats r2 = run_raw(warmup, n - n / 2, request, reply), m2 = run_mrnav(warmup, n - n / 2);
  auto avg = [](const Stats& a, const Stats& b) {
    return Stats{(a.median_ms + b.median_ms) / 2, (a.p95_ms + b.p95_ms) / 2, (a.mean_ms + b.mean_ms) / 2, (a.per_s + b.per_s) / 2};
  };
  const Stats m = avg(m1, m2), r = avg(r1, r2);
  std::printf("%-44s %10s %10s %10s %12s\n", "", "median ms", "p95 ms", "mean ms", "frames/s");
  std::printf("%-44s %10.3f %10.3f %10.3f %12.1f\n", "mrnav IgtlScanner <-> ScannerServer", m.median_ms, m.p95_ms, m.mean_ms, m.per_s);
  std::printf("%-44s %10.3f %10.3f %10.3f %12.1f\n", "peer: raw TCP ping-pong, same bytes", r.median_ms, r.p95_ms, r.mean_ms, r.per_s);
  std::printf("ratio mrnav / raw TCP (median round trip): %.2f; mrnav's own cost beyond moving the bytes: %.3f ms a frame "
              "(target: under 10 ms beyond localisation)\n",
              m.median_ms / r.median_ms, m.median_ms - r.median_ms);
  return 0;
}

#pragma once
// What the OpenIGTLink fuzz target does with one input, shared with the gtest that
// replays the kept corpus (tests/control/igtl_fuzz_corpus_test.cpp), and the seed
// messages written by mrnav's own encoder (fuzz/make_igtl_corpus.cpp writes them).
//
// One input is fed twice:
//   1. as a byte stream through a real Connection (a socketpair): header first, the size
//      limit, the body, the CRC, message after message until the stream ends or breaks;
//   2. as one message with its CRC recomputed over whatever follows the header, so that the
//      body decoders and the extended-header stripping are reached by mutated bodies too (random
//      bytes almost never carry a right CRC-64).
// Every decoded message goes to the decoder of its type, and STRING/COMMAND text on through
// the JSON the scanner server reads (the waveforms of ACQUIRE and PROPULSION, FrameTiming).
// The codec's contract: a value or mrnav::Error -- anything else escapes and is a finding.

#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "control/igtl_bytes.hpp"
#include "control/igtl_connection.hpp"
#include "control/igtl_message.hpp"
#include "control/igtl_protocol.hpp"
#include "control/igtl_types.hpp"
#include "control/projection_tracking.hpp"
#include "core/error.hpp"
#include "core/json.hpp"

namespace mrnav::fuzz {

// 1 MiB: big enough for every seed, small enough that a mutated size field cannot exhaust memory.
inline constexpr std::uint64_t kFuzzMaxBody = 1u << 20;

inline void check(bool ok, const char* what) {
  if (!ok) throw Error(ErrorCode::kInternal, std::string("fuzz invariant broken: ") + what);
}

// The decoder of the message's type; true when it gave a value.
inline bool decode_as_type(const control::igtl::Message& m) {
  namespace igtl = control::igtl;
  const std::optional<igtl::MessageType> type = igtl::message_type(m);
  if (!type) return false;  // unknown types are dropped by the receivers
  try {
    switch (*type) {
      case igtl::MessageType::kImage: {
        const Volume<float> v = igtl::decode_image(m);
        // Re-encoding what was decoded gives a body of the same layout (float32: 4 bytes a voxel).
        check(igtl::encode_image(v).size() == 72 + 4 * v.voxels().size(), "IMAGE re-encodes to its layout");
        break;
      }
      case igtl::MessageType::kTransform: igtl::decode_transform(m); break;
      case igtl::MessageType::kPoint: {
        const auto p = igtl::decode_points(m);
        check(p.size() * 136 == m.body.size(), "POINT elements fill the body");
        break;
      }
      case igtl::MessageType::kTrajectory: {
        const auto t = igtl::decode_trajectory(m);
        check(t.size() * 150 == m.body.size(), "TRAJ elements fill the body");
        break;
      }
      case igtl::MessageType::kString:
      case igtl::MessageType::kCommand: {
        const igtl::TextMessage t = igtl::decode_text(m);
        json::Json body = json::parse_text(t.text, "igtl " + t.name);  // as the scanner server reads commands
        if (body.is_object()) body.erase("id");
        if (t.name == "PROPULSION") {
          igtl::waveform_from_json(body, "igtl PROPULSION");
        } else if (t.name == "ACQUIRE" && body.is_object() && body.contains("propulsion_per_tr") && !body["propulsion_per_tr"].is_null()) {
          igtl::waveform_from_json(body["propulsion_per_tr"], "igtl ACQUIRE.propulsion_per_tr");
        } else if (t.name == igtl::device::kFrameTiming) {
          mri::AcquiredFrame f;
          igtl::frame_timing_from_json(body, f, "igtl FrameTiming");
        } else if (t.name == igtl::device::kProjection) {
          igtl::projection_from_json(body, "igtl Projection");
        } else if (t.name == "PROJECT" && body.is_object()) {  // the parts the scanner server reads
          json::ObjectReader r(body, "igtl PROJECT");
          control::read_projection_protocol(r.child("protocol"), "igtl PROJECT.protocol");
          igtl::read_vec3(r, "axis", 1.0, "igtl PROJECT");
          igtl::read_vec3(r, "center_mm", 1e-3, "igtl PROJECT");
          if (r.has("propulsion") && !r.child("propulsion").is_null()) igtl::waveform_from_json(r.child("propulsion"), "igtl PROJECT.propulsion");
        }
        break;
      }
    }
    return true;
  } catch (const Error& e) {
    if (e.code() == ErrorCode::kInternal) throw;
    return false;
  }
}

// Returns how many messages decoded as their type (both passes).
inline std::size_t decode_input(std::span<const std::uint8_t> bytes) {
  namespace igtl = control::igtl;
  const igtl::Limits limits{kFuzzMaxBody};
  std::size_t decoded = 0;

  // 1. The stream through a real connection.
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) == 0) {
    int size = 1 << 21;  // the whole input fits the socket buffer: written at once, then EOF
    setsockopt(fds[1], SOL_SOCKET, SO_SNDBUF, &size, sizeof size);
    setsockopt(fds[0], SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fds[1], bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n <= 0) break;
      sent += static_cast<std::size_t>(n);
    }
    ::close(fds[1]);
    igtl::Connection c(fds[0]);
    for (int i = 0; i < 1000 && c.is_open(); ++i) {
      try {
        const std::optional<igtl::Message> m = c.receive(0.0, limits);
        if (!m) break;
        check(m->body.size() <= limits.max_body_bytes, "a body within the limit");
        decoded += decode_as_type(*m) ? 1 : 0;
      } catch (const Error& e) {
        if (e.code() == ErrorCode::kInternal) throw;
        if (e.code() == ErrorCode::kUnavailable) break;  // the stream ended (in a message, too)
        // A bad CRC keeps the link; a bad header closes it (is_open() ends the loop).
      }
    }
  }

  // 2. One message, its CRC made right.
  if (bytes.size() >= igtl::kHeaderSize) {
    try {
      igtl::Header h = igtl::decode_header(bytes, limits);
      std::vector<std::uint8_t> body(bytes.begin() + igtl::kHeaderSize, bytes.end());
      if (body.size() > limits.max_body_bytes) body.resize(limits.max_body_bytes);
      h.body_size = body.size();
      h.crc = igtl::crc64(body);
      decoded += decode_as_type(igtl::decode_body(h, std::move(body))) ? 1 : 0;
    } catch (const Error& e) {
      if (e.code() == ErrorCode::kInternal) throw;
    }
  }
  return decoded;
}

// The seed corpus: every message type mrnav speaks, written by its own encoder (timestamps 0:
// the bytes are the same on every run), plus a header-version-2 (OpenIGTLink 3) message, an unknown
// type and a stream of three messages.
inline std::vector<std::pair<std::string, std::vector<std::uint8_t>>> seed_messages() {
  namespace igtl = control::igtl;
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> out;
  auto add = [&](const std::string& name, const std::string& type, const std::string& device, const std::vector<std::uint8_t>& body,
                 std::uint16_t version = 1) { out.emplace_back(name, igtl::encode_message(type, device, body, 0.0, version)); };

  VolumeGeometry g;
  g.dims = {4, 3, 2};
  g.spacing_m = {1e-3, 1.5e-3, 5e-3};
  g.origin_m = {-0.01, 0.02, 0.03};
  Volume<float> image(g);
  for (std::size_t i = 0; i < image.voxels().size(); ++i) image.voxels()[i] = static_cast<float>(i) * 0.5f - 3.0f;
  add("image", "IMAGE", igtl::device::kFrame, igtl::encode_image(image));

  igtl::Pose pose;
  pose.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  pose.translation_m = {0.01, -0.02, 0.005};
  add("transform", "TRANSFORM", "PLANE_0", igtl::encode_transform(pose));

  igtl::PointElement a, b;
  a.name = "capsule 0";
  a.position_m = {0.001, 0.002, 0.003};
  a.diameter_m = 0.002;
  b.name = "capsule 1";
  b.group = "GroundTruth";
  b.position_m = {-0.004, 0.0, 0.01};
  add("point", "POINT", igtl::device::kCapsule, igtl::encode_points({a, b}));

  igtl::TrajectoryElement t;
  t.name = "track";
  t.entry_m = {0.0, 0.0, 0.0};
  t.target_m = {0.01, 0.01, 0.0};
  t.radius_m = 0.001;
  add("traj", "TRAJ", igtl::device::kTrack, igtl::encode_trajectory({t, t}));

  add("string_ack", "STRING", igtl::device::kAck,
      igtl::encode_string(R"({"command": "ACQUIRE", "id": 7, "ok": true, "time_s": 1.25, "frame": 3})"));
  add("string_frame_timing", "STRING", igtl::device::kFrameTiming,
      igtl::encode_string(R"({"index": 3, "start_s": 1.0, "end_s": 1.2, "k_center_s": 1.1, "arrival_s": 1.3, "repetition_s": 0.01})"));
  add("string_acquire", "STRING", "ACQUIRE",
      igtl::encode_string(R"({"id": 8, "propulsion_per_tr": {"time_ms": [0, 1, 2], "gradient_mT_per_m": [[0, 0, 0], [10, 0, 0], [0, 0, 0]]}})"));
  add("string_project", "STRING", "PROJECT",
      igtl::encode_string(R"({"id": 12, "protocol": {"samples": 8, "te_ms": 4.5, "tr_ms": 10}, "axis": [1, 0, 0], "center_mm": [-90, -20, -90], "propulsion": {"gradient_mT_per_m": [20, 0, 0], "duration_ms": 10, "ramp_ms": 0.2}})"));
  add("string_projection", "STRING", igtl::device::kProjection,
      igtl::encode_string(R"({"index": 4, "start_s": 1.2, "k_center_s": 1.2045, "end_s": 1.22, "arrival_s": 1.2065, "axis": [0, 0, 1], "center_mm": [-90, -20, -90], "re": [0, 0.5, 1.5, 0.25], "im": [0, -0.5, 0.75, 0]})"));
  add("string_propulsion", "STRING", "PROPULSION",
      igtl::encode_string(R"({"id": 9, "gradient_mT_per_m": [0, 20, 0], "duration_ms": 50, "ramp_ms": 1})", igtl::kUsAscii));
  igtl::Command cmd;
  cmd.id = 10;
  cmd.name = "PROPULSION";
  cmd.text = R"({"id": 10, "time_ms": [0, 5], "gradient_mT_per_m": [[1, 2, 3], [0, 0, 0]]})";
  add("command_propulsion", "COMMAND", "PROPULSION", igtl::encode_command(cmd));
  add("string_v1_stop", "STRING", "STOP", igtl::encode_string(R"({"id": 11})"), 1);
  add("unknown_status", "STATUS", "Scanner", std::vector<std::uint8_t>(30, 0));

  {  // header version 2 (OpenIGTLink 3): extended header (12 bytes: sizes, message id), the content, metadata header and metadata
    igtl::ByteWriter w;
    const std::vector<std::uint8_t> content = igtl::encode_transform(pose);
    const std::string key = "Sequence", value = "GRE";
    w.u16(12);                                                  // extended header size
    w.u16(static_cast<std::uint16_t>(2 + 8));                  // metadata header: count, then per key (key size, encoding, value size)
    w.u32(static_cast<std::uint32_t>(key.size() + value.size()));  // metadata size
    w.u32(42);                                                  // message id
    w.raw(content);
    w.u16(1);
    w.u16(static_cast<std::uint16_t>(key.size()));
    w.u16(3);
    w.u32(static_cast<std::uint32_t>(value.size()));
    w.raw({reinterpret_cast<const std::uint8_t*>(key.data()), key.size()});
    w.raw({reinterpret_cast<const std::uint8_t*>(value.data()), value.size()});
    const std::vector<std::uint8_t>& body = w.bytes();
    igtl::Header h;
    h.version = 2;
    h.type = "TRANSFORM";
    h.device = "PLANE_1";
    h.body_size = body.size();
    h.crc = igtl::crc64(body);
    const auto head = igtl::encode_header(h);
    std::vector<std::uint8_t> m(head.begin(), head.end());
    m.insert(m.end(), body.begin(), body.end());
    out.emplace_back("transform_v3_metadata", std::move(m));
  }
  {  // a stream: the frame, its timing, the ACK
    std::vector<std::uint8_t> stream;
    for (const char* name : {"string_frame_timing", "image", "string_ack"})
      for (const auto& [n, bytes] : out)
        if (n == name) stream.insert(stream.end(), bytes.begin(), bytes.end());
    out.emplace_back("stream_frame_timing_image_ack", std::move(stream));
  }
  return out;
}

}  // namespace mrnav::fuzz

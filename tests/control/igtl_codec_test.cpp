// The OpenIGTLink codec: the CRC-64 against the ECMA-182 check value, headers and
// bodies built by hand byte by byte, round trips of every type, the RAS/LPS flip,
// and refusals (size limits, header/body mismatch, bad CRC, unknown versions and
// scalar types, short bodies) that throw mrnav::Error and never read out of bounds.

#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "control/igtl_bytes.hpp"
#include "control/igtl_message.hpp"
#include "control/igtl_types.hpp"
#include "core/error.hpp"

namespace mrnav::control::igtl {
namespace {

std::vector<std::uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

// Header then body (memcpy: GCC 12 misreports an insert after a std::array range as out of bounds).
std::vector<std::uint8_t> joined(const std::array<std::uint8_t, kHeaderSize>& head, const std::vector<std::uint8_t>& body) {
  std::vector<std::uint8_t> out(kHeaderSize + body.size());
  std::memcpy(out.data(), head.data(), kHeaderSize);
  if (!body.empty()) std::memcpy(out.data() + kHeaderSize, body.data(), body.size());
  return out;
}

ErrorCode code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.code();
  }
  ADD_FAILURE() << "no mrnav::Error thrown";
  return ErrorCode::kInternal;
}

TEST(IgtlCrc64, MatchesTheEcma182CheckValue) {
  // CRC-64/ECMA-182 (poly 0x42F0E1EBA9EA3693, init 0, not reflected, no xorout) of "123456789".
  EXPECT_EQ(crc64(bytes_of("123456789")), 0x6C40DF5F0B497347ull);
  EXPECT_EQ(crc64({}), 0u);
  // Incremental computation equals one pass.
  const auto a = bytes_of("1234"), b = bytes_of("56789");
  EXPECT_EQ(crc64(b, crc64(a)), 0x6C40DF5F0B497347ull);
}

TEST(IgtlHeader, HandBuiltBytesDecode) {
  ByteWriter w;
  w.u16(1);
  w.fixed_string("STRING", 12, "t");
  w.fixed_string("Dev", 20, "t");
  w.u64((std::uint64_t{7} << 32) | 0x80000000u);  // 7.5 s
  const std::vector<std::uint8_t> body = encode_string("hi", kUsAscii);
  w.u64(body.size());
  w.u64(crc64(body));
  ASSERT_EQ(w.bytes().size(), kHeaderSize);
  std::vector<std::uint8_t> all = w.bytes();
  all.insert(all.end(), body.begin(), body.end());
  const Message m = decode_message(all);
  EXPECT_EQ(m.header.version, 1);
  EXPECT_EQ(m.header.type, "STRING");
  EXPECT_EQ(m.header.device, "Dev");
  EXPECT_DOUBLE_EQ(timestamp_to_s(m.header.timestamp), 7.5);
  EXPECT_EQ(decode_string(m), "hi");
  // The string body by hand: encoding 3, length 2, "hi".
  EXPECT_EQ(body, (std::vector<std::uint8_t>{0, 3, 0, 2, 'h', 'i'}));
}

TEST(IgtlHeader, RoundTripKeepsFieldsAndFullLengthNames) {
  const std::vector<std::uint8_t> body = {1, 2, 3};
  const auto bytes = encode_message("ABCDEFGHIJKL", "01234567890123456789", body, 12.25);
  const Message m = decode_message(bytes);
  EXPECT_EQ(m.header.type, "ABCDEFGHIJKL");  // 12 bytes, no terminating NUL on the wire
  EXPECT_EQ(m.header.device, "01234567890123456789");
  EXPECT_EQ(m.body, body);
  EXPECT_DOUBLE_EQ(timestamp_to_s(m.header.timestamp), 12.25);
  EXPECT_EQ(code_of([] { encode_message("ABCDEFGHIJKLM", "d", {}); }), ErrorCode::kInvalidInput);
}

TEST(IgtlHeader, Refusals) {
  const std::vector<std::uint8_t> body(100, 7);
  const auto good = encode_message("STRING", "d", body);
  auto bad_crc = good;
  bad_crc.back() ^= 1;
  EXPECT_EQ(code_of([&] { decode_message(bad_crc); }), ErrorCode::kDataLoss);
  auto short_body = good;
  short_body.pop_back();
  EXPECT_EQ(code_of([&] { decode_message(short_body); }), ErrorCode::kDataLoss);
  auto long_body = good;
  long_body.push_back(0);
  EXPECT_EQ(code_of([&] { decode_message(long_body); }), ErrorCode::kDataLoss);
  EXPECT_EQ(code_of([&] { decode_message(std::span<const std::uint8_t>(good).first(30)); }), ErrorCode::kDataLoss);
  Limits small;
  small.max_body_bytes = 99;
  EXPECT_EQ(code_of([&] { decode_message(good, small); }), ErrorCode::kInvalidInput);
  auto version = good;
  version[1] = 9;
  EXPECT_EQ(code_of([&] { decode_message(version); }), ErrorCode::kInvalidInput);
  version[1] = 3;  // the protocol defines header versions 1 and 2 only
  EXPECT_EQ(code_of([&] { decode_message(version); }), ErrorCode::kInvalidInput);
  // mrnav writes version 1 only: a 2 would announce an extended header it does not write.
  EXPECT_EQ(code_of([] { encode_message("STRING", "d", {}, 0.0, 2); }), ErrorCode::kInvalidInput);
  auto control_char = good;
  control_char[3] = 0x01;  // inside the type name
  EXPECT_EQ(code_of([&] { decode_message(control_char); }), ErrorCode::kInvalidInput);
  // A huge declared size is refused from the header alone, before any allocation.
  auto huge = good;
  for (int i = 0; i < 8; ++i) huge[42 + i] = 0xff;
  EXPECT_EQ(code_of([&] { decode_header(huge, Limits{}); }), ErrorCode::kInvalidInput);
}

TEST(IgtlHeader, Version2ExtendedHeaderAndMetadataAreStripped) {  // OpenIGTLink 3
  ByteWriter body;
  body.u16(12);  // extended header size
  body.u16(2);   // metadata header size
  body.u32(3);   // metadata size
  body.u32(42);  // message id
  body.raw(encode_string("v3"));
  body.raw(std::vector<std::uint8_t>{0, 0, 'a', 'b', 'c'});
  Header h;
  h.version = 2;
  h.type = "STRING";
  h.device = "d";
  h.body_size = body.bytes().size();
  h.crc = crc64(body.bytes());
  const std::vector<std::uint8_t> all = joined(encode_header(h), body.bytes());
  EXPECT_EQ(decode_string(decode_message(all)), "v3");
  // Extended sizes that do not fit the body.
  std::vector<std::uint8_t> bad = body.bytes();
  bad[7] = 200;
  h.crc = crc64(bad);
  const std::vector<std::uint8_t> all2 = joined(encode_header(h), bad);
  EXPECT_EQ(code_of([&] { decode_message(all2); }), ErrorCode::kDataLoss);
}

TEST(IgtlCoordinates, RasLpsNegatesXAndY) {
  EXPECT_EQ(flip_ras_lps(Eigen::Vector3d(1, 2, 3)), Eigen::Vector3d(-1, -2, 3));
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_TRUE(flip_ras_lps(flip_ras_lps(r)).isApprox(r));
  // The flipped rotation maps flipped vectors: F R F (F v) = F (R v).
  const Eigen::Vector3d v(0.1, -0.4, 0.7);
  EXPECT_TRUE((flip_ras_lps(r) * flip_ras_lps(v)).isApprox(flip_ras_lps(Eigen::Vector3d(r * v))));
}

Volume<float> test_image() {
  VolumeGeometry g;
  g.dims = {4, 3, 2};
  g.spacing_m = {1e-3, 2e-3, 5e-3};
  g.origin_m = {0.01, -0.02, 0.03};
  g.direction = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Volume<float> v(g);
  for (std::size_t i = 0; i < v.voxels().size(); ++i) v.voxels()[i] = static_cast<float>(i) * 1.5f - 3.0f;
  return v;
}

TEST(IgtlImage, HandBuiltRasMessageDecodesToLps) {
  // A 2x1x1 uint16 little-endian image, 1 mm voxels along RAS x (= -x in LPS), centred at RAS (10, 20, 30) mm.
  ByteWriter w;
  w.u16(1), w.u8(1), w.u8(5), w.u8(2), w.u8(1);
  w.u16(2), w.u16(1), w.u16(1);
  for (float f : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 10.f, 20.f, 30.f}) w.f32(f);
  w.u16(0), w.u16(0), w.u16(0), w.u16(2), w.u16(1), w.u16(1);  // subvolume offset, then size
  w.raw(std::vector<std::uint8_t>{0x34, 0x12, 0xff, 0xff});
  const Message m = decode_message(encode_message("IMAGE", "Frame", w.bytes()));
  const Volume<float> v = decode_image(m);
  EXPECT_EQ(v.dims(), (std::array<std::size_t, 3>{2, 1, 1}));
  EXPECT_FLOAT_EQ(v.voxels()[0], 0x1234);
  EXPECT_FLOAT_EQ(v.voxels()[1], 65535.0f);
  const VolumeGeometry& g = v.geometry();
  EXPECT_TRUE(g.direction.col(0).isApprox(Eigen::Vector3d(-1, 0, 0)));
  EXPECT_TRUE(g.direction.col(1).isApprox(Eigen::Vector3d(0, -1, 0)));
  // The centre is half a voxel beyond the first voxel along i: LPS (-10, -20, 30) mm minus 0.5 mm * (-x).
  EXPECT_TRUE(g.origin_m.isApprox(Eigen::Vector3d(-0.0095, -0.020, 0.030), 1e-9));
  EXPECT_NEAR(g.spacing_m[0], 1e-3, 1e-9);
}

TEST(IgtlImage, RoundTripKeepsVoxelsAndGeometry) {
  const Volume<float> v = test_image();
  const Volume<float> back = decode_image(decode_message(encode_message("IMAGE", "Frame", encode_image(v))));
  EXPECT_EQ(back.voxels(), v.voxels());
  // float32 on the wire in mm: 1e-6 m is far above its rounding at 30 mm.
  EXPECT_TRUE(back.geometry().approx_equal(v.geometry(), 1e-6, 1e-6));
}

TEST(IgtlImage, Refusals) {
  const std::vector<std::uint8_t> good = encode_image(test_image());
  auto decode = [](std::vector<std::uint8_t> b) { decode_image(decode_message(encode_message("IMAGE", "f", b))); };
  auto truncated = good;
  truncated.pop_back();
  EXPECT_EQ(code_of([&] { decode(truncated); }), ErrorCode::kDataLoss);
  auto scalar = good;
  scalar[3] = 9;
  EXPECT_EQ(code_of([&] { decode(scalar); }), ErrorCode::kInvalidInput);
  auto comps = good;
  comps[2] = 3;
  EXPECT_EQ(code_of([&] { decode(comps); }), ErrorCode::kInvalidInput);
  auto big_dims = good;  // 65535 x 3 x 2 voxels declared: refused by the size check, not allocated
  big_dims[6] = big_dims[7] = 0xff;
  big_dims[66] = big_dims[67] = 0xff;  // the subvolume size too
  EXPECT_EQ(code_of([&] { decode(big_dims); }), ErrorCode::kDataLoss);
  auto sub = good;
  sub[61] = 1;  // subvolume offset
  EXPECT_EQ(code_of([&] { decode(sub); }), ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of([&] { decode(std::vector<std::uint8_t>(good.begin(), good.begin() + 10)); }), ErrorCode::kDataLoss);
  EXPECT_EQ(code_of([&] { decode_image(decode_message(encode_message("STRING", "f", good))); }), ErrorCode::kInvalidInput);
}

TEST(IgtlTransform, HandBuiltAndRoundTrip) {
  ByteWriter w;  // identity rotation, RAS translation (1, 2, 3) mm
  for (float f : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 1.f, 2.f, 3.f}) w.f32(f);
  const Pose p = decode_transform(decode_message(encode_message("TRANSFORM", "PLANE_0", w.bytes())));
  EXPECT_TRUE(p.translation_m.isApprox(Eigen::Vector3d(-1e-3, -2e-3, 3e-3)));
  EXPECT_TRUE(p.rotation.isIdentity());
  Pose q;
  q.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  q.translation_m = {0.01, 0.02, -0.03};
  const Pose back = decode_transform(decode_message(encode_message("TRANSFORM", "Capsule", encode_transform(q))));
  EXPECT_TRUE(back.rotation.isApprox(q.rotation, 1e-6));
  EXPECT_TRUE(back.translation_m.isApprox(q.translation_m, 1e-6));
  EXPECT_EQ(code_of([&] { decode_transform(decode_message(encode_message("TRANSFORM", "x", std::vector<std::uint8_t>(47)))); }),
            ErrorCode::kDataLoss);
}

TEST(IgtlPointAndTraj, RoundTripAndLayoutSizes) {
  PointElement a;
  a.name = "capsule 0";
  a.position_m = {0.01, -0.02, 0.005};
  a.diameter_m = 0.006;
  a.owner = "mrnav";
  const auto body = encode_points({a, a});
  EXPECT_EQ(body.size(), 2u * 136u);
  const auto back = decode_points(decode_message(encode_message("POINT", "Capsule", body)));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].name, "capsule 0");
  EXPECT_EQ(back[1].owner, "mrnav");
  EXPECT_TRUE(back[1].position_m.isApprox(a.position_m, 1e-6));
  EXPECT_NEAR(back[1].diameter_m, 0.006, 1e-9);
  // The wire is RAS: x and y of the position are negated (bytes 100..111, big-endian float32).
  ByteReader r(std::span<const std::uint8_t>(body).subspan(100, 12), "t");
  EXPECT_FLOAT_EQ(r.f32(), -10.0f);
  EXPECT_FLOAT_EQ(r.f32(), 20.0f);
  EXPECT_FLOAT_EQ(r.f32(), 5.0f);
  auto odd = body;
  odd.pop_back();
  EXPECT_EQ(code_of([&] { decode_points(decode_message(encode_message("POINT", "c", odd))); }), ErrorCode::kDataLoss);

  TrajectoryElement t;
  t.name = "track";
  t.entry_m = {0.0, 0.01, 0.02};
  t.target_m = {0.03, 0.04, 0.05};
  t.radius_m = 0.002;
  const auto tb = encode_trajectory({t});
  EXPECT_EQ(tb.size(), 150u);
  const auto tback = decode_trajectory(decode_message(encode_message("TRAJ", "Track", tb)));
  ASSERT_EQ(tback.size(), 1u);
  EXPECT_TRUE(tback[0].target_m.isApprox(t.target_m, 1e-6));
  EXPECT_EQ(tback[0].type, 3);
}

TEST(IgtlStringAndCommand, RoundTripAndRefusals) {
  const std::string text = R"({"gradient_mT_per_m": [1, 2, 3], "duration_ms": 50})";
  EXPECT_EQ(decode_string(decode_message(encode_message("STRING", "PROPULSION", encode_string(text)))), text);
  Command c{17, "PROPULSION", text, kUtf8};
  const Command back = decode_command(decode_message(encode_message("COMMAND", "mrnav", encode_command(c))));
  EXPECT_EQ(back.id, 17u);
  EXPECT_EQ(back.name, "PROPULSION");
  EXPECT_EQ(back.text, text);
  auto lying = encode_string("abc");
  lying[3] = 200;  // says 200 bytes follow
  EXPECT_EQ(code_of([&] { decode_string(decode_message(encode_message("STRING", "d", lying))); }), ErrorCode::kDataLoss);
  auto cmd = encode_command(c);
  cmd[29] ^= 0x40;  // the length
  EXPECT_EQ(code_of([&] { decode_command(decode_message(encode_message("COMMAND", "d", cmd))); }), ErrorCode::kDataLoss);
  EXPECT_EQ(code_of([&] { encode_string(std::string(70000, 'x')); }), ErrorCode::kInvalidInput);
}

TEST(IgtlDecoders, RandomBytesNeverCrash) {
  // Every decoder on random bodies of random sizes: either a value or mrnav::Error, nothing else.
  std::mt19937 rng(5);
  const char* types[] = {"IMAGE", "TRANSFORM", "POINT", "TRAJ", "STRING", "COMMAND"};
  int errors = 0;
  for (int n = 0; n < 3000; ++n) {
    std::vector<std::uint8_t> body(std::uniform_int_distribution<std::size_t>(0, 400)(rng));
    for (auto& b : body) b = static_cast<std::uint8_t>(rng());
    if (n % 2 == 0 && body.size() > 72) body[0] = 0, body[1] = 1, body[2] = 1, body[3] = 3, body[4] = 1, body[5] = 1;
    const Message m{Header{2, types[n % 6], "d", 0, body.size(), 0}, body};
    try {
      switch (n % 6) {
        case 0: decode_image(m); break;
        case 1: decode_transform(m); break;
        case 2: decode_points(m); break;
        case 3: decode_trajectory(m); break;
        case 4: decode_string(m); break;
        default: decode_command(m); break;
      }
    } catch (const Error&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 1000);  // most random bodies do not fit a layout
}

}  // namespace
}  // namespace mrnav::control::igtl

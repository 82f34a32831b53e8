#include "control/igtl_types.hpp"

#include <bit>
#include <cmath>
#include <cstring>

#include "control/igtl_bytes.hpp"
#include "core/error.hpp"

namespace mrnav::control::igtl {

const std::vector<MessageType>& message_types() {
  static const std::vector<MessageType> types{MessageType::kImage,      MessageType::kTransform, MessageType::kPoint,
                                              MessageType::kTrajectory, MessageType::kString,    MessageType::kCommand};
  return types;
}

std::string_view wire_name(MessageType type) {
  switch (type) {
    case MessageType::kImage: return "IMAGE";
    case MessageType::kTransform: return "TRANSFORM";
    case MessageType::kPoint: return "POINT";
    case MessageType::kTrajectory: return "TRAJ";
    case MessageType::kString: return "STRING";
    case MessageType::kCommand: return "COMMAND";
  }
  return "?";
}

std::optional<MessageType> message_type(const Message& m) {
  for (MessageType t : message_types())
    if (m.header.type == wire_name(t)) return t;
  return std::nullopt;
}

std::vector<std::uint8_t> encode_message(MessageType type, const std::string& device, std::span<const std::uint8_t> body,
                                         double timestamp_s) {
  return encode_message(std::string(wire_name(type)), device, body, timestamp_s);
}
namespace {

constexpr double kMm = 1e3;  // wire mm <-> metres inside

void expect_type(const Message& m, MessageType type) {
  if (m.header.type != wire_name(type))
    throw Error(ErrorCode::kInvalidInput, "igtl: a " + m.header.type + " message decoded as " + std::string(wire_name(type)));
}

std::string where(const Message& m) { return "igtl " + m.header.type + " \"" + m.header.device + "\""; }

void exact_size(const Message& m, std::size_t expected) {
  if (m.body.size() != expected)
    throw Error(ErrorCode::kDataLoss, where(m) + ": body of " + std::to_string(m.body.size()) + " bytes, the layout needs " +
                                          std::to_string(expected));
}

void put_mm(ByteWriter& w, const Eigen::Vector3d& lps_m) {
  const Eigen::Vector3d ras = flip_ras_lps(lps_m) * kMm;
  for (int a = 0; a < 3; ++a) w.f32(static_cast<float>(ras[a]));
}

Eigen::Vector3d get_mm(ByteReader& r, bool ras = true) {
  Eigen::Vector3d v;
  for (int a = 0; a < 3; ++a) v[a] = r.f32();
  if (!v.allFinite()) throw Error(ErrorCode::kInvalidInput, r.where() + ": a coordinate is not finite");
  return (ras ? flip_ras_lps(v) : v) / kMm;
}

constexpr std::uint32_t byteswap32(std::uint32_t v) {  // std::byteswap is C++23
  return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
}

std::size_t scalar_bytes(std::uint8_t type) {
  switch (type) {
    case 2: case 3: return 1;
    case 4: case 5: return 2;
    case 6: case 7: case 10: return 4;
    case 11: return 8;
    default: return 0;
  }
}

float scalar_at(const std::uint8_t* p, std::uint8_t type, bool big_endian) {
  const std::size_t n = scalar_bytes(type);
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(p[big_endian ? i : n - 1 - i]) << (8 * (n - 1 - i));
  switch (type) {
    case 2: return static_cast<float>(static_cast<std::int8_t>(v));
    case 3: return static_cast<float>(static_cast<std::uint8_t>(v));
    case 4: return static_cast<float>(static_cast<std::int16_t>(v));
    case 5: return static_cast<float>(static_cast<std::uint16_t>(v));
    case 6: return static_cast<float>(static_cast<std::int32_t>(v));
    case 7: return static_cast<float>(static_cast<std::uint32_t>(v));
    case 10: return std::bit_cast<float>(static_cast<std::uint32_t>(v));
    default: return static_cast<float>(std::bit_cast<double>(v));
  }
}

}  // namespace

Eigen::Vector3d flip_ras_lps(const Eigen::Vector3d& v) { return {-v.x(), -v.y(), v.z()}; }

Eigen::Matrix3d flip_ras_lps(const Eigen::Matrix3d& r) {
  const Eigen::Matrix3d f = Eigen::Vector3d(-1.0, -1.0, 1.0).asDiagonal();
  return f * r * f;
}

std::vector<std::uint8_t> encode_image(const Volume<float>& image) {
  const VolumeGeometry& g = image.geometry();
  for (std::size_t d : g.dims)
    if (d == 0 || d > 65535) throw Error(ErrorCode::kInvalidInput, "igtl IMAGE: dimension " + std::to_string(d) + " outside 1..65535");
  ByteWriter w;
  w.u16(1);   // image header version
  w.u8(1);    // components
  w.u8(10);   // float32
  w.u8(1);    // big endian
  w.u8(1);    // RAS
  for (std::size_t d : g.dims) w.u16(static_cast<std::uint16_t>(d));
  Eigen::Vector3d center = g.origin_m;
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d axis = flip_ras_lps(Eigen::Vector3d(g.direction.col(a))) * g.spacing_m[a] * kMm;
    for (int c = 0; c < 3; ++c) w.f32(static_cast<float>(axis[c]));
    center += g.direction.col(a) * g.spacing_m[a] * (static_cast<double>(g.dims[static_cast<std::size_t>(a)]) - 1.0) / 2.0;
  }
  put_mm(w, center);
  for (int a = 0; a < 3; ++a) w.u16(0);  // the whole volume as one subvolume: offset 0, then its size
  for (std::size_t d : g.dims) w.u16(static_cast<std::uint16_t>(d));
  // The pixels in bulk: copied as they are where the host is big-endian like the wire,
  // else byte-swapped word by word into the sized buffer (a loop the compiler vectorises).
  std::vector<std::uint8_t>& out = w.bytes();
  const std::vector<float>& px = image.voxels();
  const std::size_t head = out.size();
  out.resize(head + 4 * px.size());
  if constexpr (std::endian::native == std::endian::big) {
    std::memcpy(out.data() + head, px.data(), 4 * px.size());
  } else {
    std::uint8_t* dst = out.data() + head;
    for (std::size_t i = 0; i < px.size(); ++i) {
      const std::uint32_t v = byteswap32(std::bit_cast<std::uint32_t>(px[i]));
      std::memcpy(dst + 4 * i, &v, 4);
    }
  }
  return std::move(out);
}

Volume<float> decode_image(const Message& m) {
  expect_type(m, MessageType::kImage);
  ByteReader r(m.body, where(m));
  const std::uint16_t version = r.u16();
  if (version != 1 && version != 2) throw Error(ErrorCode::kInvalidInput, where(m) + ": image header version " + std::to_string(version));
  const std::uint8_t components = r.u8(), scalar = r.u8(), endian = r.u8(), coord = r.u8();
  if (components != 1) throw Error(ErrorCode::kInvalidInput, where(m) + ": " + std::to_string(components) + " components (1 supported)");
  if (scalar_bytes(scalar) == 0) throw Error(ErrorCode::kInvalidInput, where(m) + ": unknown scalar type " + std::to_string(scalar));
  if (endian != 1 && endian != 2) throw Error(ErrorCode::kInvalidInput, where(m) + ": unknown endian " + std::to_string(endian));
  if (coord != 1 && coord != 2) throw Error(ErrorCode::kInvalidInput, where(m) + ": unknown coordinate system " + std::to_string(coord));
  VolumeGeometry g;
  for (std::size_t& d : g.dims) d = r.u16();
  Eigen::Vector3d axes[3];
  for (Eigen::Vector3d& a : axes) a = get_mm(r, coord == 1);
  const Eigen::Vector3d center = get_mm(r, coord == 1);
  std::array<std::size_t, 3> sub{}, offset{};
  for (std::size_t& o : offset) o = r.u16();  // the subvolume: offset first, then size (igtl_image.h)
  for (std::size_t& s : sub) s = r.u16();
  for (int a = 0; a < 3; ++a) {
    const std::size_t ua = static_cast<std::size_t>(a);
    if (g.dims[ua] == 0) throw Error(ErrorCode::kInvalidInput, where(m) + ": a zero image dimension");
    if (sub[ua] != g.dims[ua] || offset[ua] != 0)
      throw Error(ErrorCode::kInvalidInput, where(m) + ": a partial subvolume (only whole images are supported)");
    g.spacing_m[a] = axes[a].norm();
    if (!(g.spacing_m[a] > 0.0)) throw Error(ErrorCode::kInvalidInput, where(m) + ": a zero axis in the image matrix");
    g.direction.col(a) = axes[a] / g.spacing_m[a];
  }
  g.origin_m = center;
  for (int a = 0; a < 3; ++a)
    g.origin_m -= g.direction.col(a) * g.spacing_m[a] * (static_cast<double>(g.dims[static_cast<std::size_t>(a)]) - 1.0) / 2.0;
  const std::size_t bytes = scalar_bytes(scalar);
  exact_size(m, 72 + g.voxel_count() * bytes);  // before allocating: the voxel count is bounded by the body
  Volume<float> image(g);
  const std::span<const std::uint8_t> px = r.take(g.voxel_count() * bytes);
  std::vector<float>& out = image.voxels();
  if (scalar == 10) {  // float32, the common case: copied in bulk, swapped only when the orders differ
    std::memcpy(out.data(), px.data(), px.size());
    if ((endian == 1) != (std::endian::native == std::endian::big))
      for (float& v : out) v = std::bit_cast<float>(byteswap32(std::bit_cast<std::uint32_t>(v)));
  } else {
    for (std::size_t i = 0; i < g.voxel_count(); ++i) out[i] = scalar_at(px.data() + i * bytes, scalar, endian == 1);
  }
  return image;
}

std::vector<std::uint8_t> encode_transform(const Pose& p) {
  ByteWriter w;
  const Eigen::Matrix3d r = flip_ras_lps(p.rotation);
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) w.f32(static_cast<float>(r(row, c)));
  put_mm(w, p.translation_m);
  return std::move(w.bytes());
}

Pose decode_transform(const Message& m) {
  expect_type(m, MessageType::kTransform);
  exact_size(m, 48);
  ByteReader r(m.body, where(m));
  Eigen::Matrix3d ras;
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) ras(row, c) = r.f32();
  if (!ras.allFinite()) throw Error(ErrorCode::kInvalidInput, where(m) + ": a matrix entry is not finite");
  Pose p;
  p.rotation = flip_ras_lps(ras);
  p.translation_m = get_mm(r);
  return p;
}

std::vector<std::uint8_t> encode_points(const std::vector<PointElement>& points) {
  ByteWriter w;
  for (const PointElement& p : points) {
    w.fixed_string(p.name, 64, "igtl POINT name");
    w.fixed_string(p.group, 32, "igtl POINT group");
    for (std::uint8_t c : p.rgba) w.u8(c);
    put_mm(w, p.position_m);
    w.f32(static_cast<float>(p.diameter_m * kMm));
    w.fixed_string(p.owner, 20, "igtl POINT owner");
  }
  return std::move(w.bytes());
}

std::vector<PointElement> decode_points(const Message& m) {
  expect_type(m, MessageType::kPoint);
  if (m.body.size() % 136 != 0) exact_size(m, (m.body.size() / 136 + 1) * 136);
  ByteReader r(m.body, where(m));
  std::vector<PointElement> out;
  while (r.remaining() > 0) {
    PointElement p;
    p.name = r.fixed_string(64);
    p.group = r.fixed_string(32);
    for (std::uint8_t& c : p.rgba) c = r.u8();
    p.position_m = get_mm(r);
    p.diameter_m = r.f32() / kMm;
    p.owner = r.fixed_string(20);
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<std::uint8_t> encode_trajectory(const std::vector<TrajectoryElement>& elements) {
  ByteWriter w;
  for (const TrajectoryElement& t : elements) {
    w.fixed_string(t.name, 64, "igtl TRAJ name");
    w.fixed_string(t.group, 32, "igtl TRAJ group");
    w.u8(static_cast<std::uint8_t>(t.type));
    w.u8(0);
    for (std::uint8_t c : t.rgba) w.u8(c);
    put_mm(w, t.entry_m);
    put_mm(w, t.target_m);
    w.f32(static_cast<float>(t.radius_m * kMm));
    w.fixed_string(t.owner, 20, "igtl TRAJ owner");
  }
  return std::move(w.bytes());
}

std::vector<TrajectoryElement> decode_trajectory(const Message& m) {
  expect_type(m, MessageType::kTrajectory);
  if (m.body.size() % 150 != 0) exact_size(m, (m.body.size() / 150 + 1) * 150);
  ByteReader r(m.body, where(m));
  std::vector<TrajectoryElement> out;
  while (r.remaining() > 0) {
    TrajectoryElement t;
    t.name = r.fixed_string(64);
    t.group = r.fixed_string(32);
    t.type = static_cast<std::int8_t>(r.u8());
    r.u8();
    for (std::uint8_t& c : t.rgba) c = r.u8();
    t.entry_m = get_mm(r);
    t.target_m = get_mm(r);
    t.radius_m = r.f32() / kMm;
    t.owner = r.fixed_string(20);
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<std::uint8_t> encode_string(const std::string& text, std::uint16_t encoding) {
  if (text.size() > 65535) throw Error(ErrorCode::kInvalidInput, "igtl STRING: text of " + std::to_string(text.size()) + " bytes (65535 at most)");
  ByteWriter w;
  w.u16(encoding);
  w.u16(static_cast<std::uint16_t>(text.size()));
  // Byte by byte: GCC 12 flags the bulk insert of a string's bytes as an overflow (-Wstringop-overflow, a false positive).
  for (const char c : text) w.u8(static_cast<std::uint8_t>(c));
  return std::move(w.bytes());
}

std::string decode_string(const Message& m) {
  expect_type(m, MessageType::kString);
  ByteReader r(m.body, where(m));
  r.u16();  // encoding: kept as bytes
  const std::uint16_t n = r.u16();
  exact_size(m, 4u + n);
  const std::span<const std::uint8_t> s = r.take(n);
  return std::string(reinterpret_cast<const char*>(s.data()), s.size());
}

std::vector<std::uint8_t> encode_command(const Command& c) {
  ByteWriter w;
  w.u32(c.id);
  w.fixed_string(c.name, 20, "igtl COMMAND name");
  w.u16(c.encoding);
  w.u32(static_cast<std::uint32_t>(c.text.size()));
  w.raw({reinterpret_cast<const std::uint8_t*>(c.text.data()), c.text.size()});
  return std::move(w.bytes());
}

TextMessage decode_text(const Message& m) {
  const std::optional<MessageType> type = message_type(m);
  if (type == MessageType::kString) return {m.header.device, decode_string(m)};
  if (type == MessageType::kCommand) {
    Command c = decode_command(m);
    return {std::move(c.name), std::move(c.text)};
  }
  throw Error(ErrorCode::kInvalidInput, "igtl: a " + m.header.type + " message read as text (STRING or COMMAND)");
}

Command decode_command(const Message& m) {
  expect_type(m, MessageType::kCommand);
  ByteReader r(m.body, where(m));
  Command c;
  c.id = r.u32();
  c.name = r.fixed_string(20);
  c.encoding = r.u16();
  const std::uint32_t n = r.u32();
  exact_size(m, 30u + static_cast<std::size_t>(n));
  const std::span<const std::uint8_t> s = r.take(n);
  c.text.assign(reinterpret_cast<const char*>(s.data()), s.size());
  return c;
}

}  // namespace mrnav::control::igtl

#pragma once
// The OpenIGTLink message bodies mrnav speaks (protocol version 1/2 layouts;
// COMMAND is protocol 3's body, sent here under a version-1 header), as plain
// structs in mrnav's frame: positions in metres, LPS. The wire is RAS in mm;
// flip_ras_lps() is the one place x and y are negated.
//   IMAGE     72-byte image header (4x4 geometry as t, s, n = axes x spacing, p = the volume's centre;
//             subvolume offset[3], then size[3]) + pixels
//   TRANSFORM 12 float32: the rotation column by column, then the translation (mm)
//   POINT     136 bytes per point: name[64], group[32], rgba, position (mm), diameter (mm), owner[20]
//   TRAJ      150 bytes per element: name[64], group[32], type, reserved, rgba, entry, target (mm), radius, owner[20]
//   STRING    uint16 encoding (MIBenum, 3 = US-ASCII, 106 = UTF-8), uint16 length, bytes
//   COMMAND   uint32 id, name[20], uint16 encoding, uint32 length, bytes
// Decoders check the body size against the layout exactly (a mismatch is kDataLoss) and refuse what
// they do not support (kInvalidInput) -- multi-component images, partial subvolumes, unknown scalar
// types -- naming the message.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "control/igtl_message.hpp"
#include "core/volume.hpp"

namespace mrnav::control::igtl {

// The message types mrnav speaks, one table: the enum inside, the name on the wire at the
// boundary. Server, client and fuzz target each switch over MessageType, so a new type is a
// compile error at each of them (-Wswitch) until it is handled.
enum class MessageType { kImage, kTransform, kPoint, kTrajectory, kString, kCommand };
const std::vector<MessageType>& message_types();
std::string_view wire_name(MessageType type);
// nullopt: a type mrnav does not read (the caller drops it, naming m.header.type).
std::optional<MessageType> message_type(const Message& m);
// encode_message with the wire name of `type`.
std::vector<std::uint8_t> encode_message(MessageType type, const std::string& device, std::span<const std::uint8_t> body,
                                         double timestamp_s);

// RAS <-> LPS (an involution): x and y negated.
Eigen::Vector3d flip_ras_lps(const Eigen::Vector3d& v);
Eigen::Matrix3d flip_ras_lps(const Eigen::Matrix3d& rotation);  // F R F with F = diag(-1, -1, 1)

// IMAGE: one component; decoded as float whatever the wire's scalar type, encoded as float32.
std::vector<std::uint8_t> encode_image(const Volume<float>& image);
Volume<float> decode_image(const Message& m);

// TRANSFORM: a rigid (or affine) pose, LPS metres.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
};
std::vector<std::uint8_t> encode_transform(const Pose& pose);
Pose decode_transform(const Message& m);

struct PointElement {
  std::string name, group = "Capsule", owner;
  std::array<std::uint8_t, 4> rgba{255, 0, 0, 255};
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double diameter_m = 0.0;
};
std::vector<std::uint8_t> encode_points(const std::vector<PointElement>& points);
std::vector<PointElement> decode_points(const Message& m);

struct TrajectoryElement {
  std::string name, group = "Track", owner;
  std::int8_t type = 3;  // 1: entry only, 2: target only, 3: both
  std::array<std::uint8_t, 4> rgba{0, 255, 0, 255};
  Eigen::Vector3d entry_m = Eigen::Vector3d::Zero(), target_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};
std::vector<std::uint8_t> encode_trajectory(const std::vector<TrajectoryElement>& elements);
std::vector<TrajectoryElement> decode_trajectory(const Message& m);

inline constexpr std::uint16_t kUsAscii = 3, kUtf8 = 106;
std::vector<std::uint8_t> encode_string(const std::string& text, std::uint16_t encoding = kUtf8);
std::string decode_string(const Message& m);

struct Command {
  std::uint32_t id = 0;
  std::string name;  // up to 20 bytes
  std::string text;
  std::uint16_t encoding = kUtf8;
};
std::vector<std::uint8_t> encode_command(const Command& c);
Command decode_command(const Message& m);

// STRING and COMMAND both carry text: its name is the device of a STRING, the command name of a
// COMMAND. Throws kInvalidInput for a message of another type.
struct TextMessage {
  std::string name, text;
};
TextMessage decode_text(const Message& m);

}  // namespace mrnav::control::igtl

#pragma once
// OpenIGTLink framing (header version 1, as protocol versions 1 and 2 write it;
// header version 2, OpenIGTLink 3's, has its extended header and metadata stripped on decoding): the 58-byte header -- uint16 version, char[12]
// type, char[20] device name, uint64 timestamp (32.32 fixed-point seconds),
// uint64 body size, uint64 CRC-64 (ECMA-182) of the body -- followed by the
// body. Decoding is defensive: a body larger than the configured maximum, a
// header whose size does not match the bytes, a bad CRC, names with control
// characters or an unknown version are rejected with mrnav::Error, never read
// past the end, and never allocate more than the maximum.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace mrnav::control::igtl {

inline constexpr std::size_t kHeaderSize = 58;
inline constexpr std::size_t kTypeSize = 12;
inline constexpr std::size_t kDeviceSize = 20;

struct Header {
  std::uint16_t version = 1;
  std::string type;    // "IMAGE", "TRANSFORM", "POINT", "TRAJ", "STRING", "COMMAND", ...
  std::string device;  // the device name the message is for ("Capsule", "PLANE_0", ...)
  std::uint64_t timestamp = 0;  // upper 32 bits: seconds since the epoch, lower: fraction
  std::uint64_t body_size = 0;
  std::uint64_t crc = 0;
};

struct Limits {
  std::uint64_t max_body_bytes = 64ull << 20;  // 64 MiB: a 512^3 float volume would not pass; frames do
};

struct Message {
  Header header;
  std::vector<std::uint8_t> body;  // the content (for header version 2: without extended header and metadata)
};

// CRC-64 as the protocol defines it: ECMA-182 polynomial 0x42F0E1EBA9EA3693, MSB first, initial 0, no final xor.
std::uint64_t crc64(std::span<const std::uint8_t> data, std::uint64_t crc = 0);

std::uint64_t timestamp_from_s(double seconds_since_epoch);
double timestamp_to_s(std::uint64_t timestamp);
double wall_clock_s();  // seconds since the epoch, for timestamps

std::array<std::uint8_t, kHeaderSize> encode_header(const Header& header);
// Checks the version (1 or 2), the names and the body size against the limits; not the CRC (the body is not here).
Header decode_header(std::span<const std::uint8_t> bytes, const Limits& limits);
// Checks the CRC and, for header version 2, strips the extended header and metadata (bounded by the body).
Message decode_body(const Header& header, std::vector<std::uint8_t> body);

// A whole message: header with the body's size and CRC, then the body.
// Header version 1 only: what OpenIGTLink's protocol versions 1 and 2 write and Debian's libopenigtlink
// 1.11 expects (a 2 announces OpenIGTLink 3's extended header, which mrnav does not write).
std::vector<std::uint8_t> encode_message(const std::string& type, const std::string& device, std::span<const std::uint8_t> body,
                                         double timestamp_s = 0.0, std::uint16_t version = 1);
// Exactly one message in `bytes` (its header size must match what follows).
Message decode_message(std::span<const std::uint8_t> bytes, const Limits& limits = {});

}  // namespace mrnav::control::igtl

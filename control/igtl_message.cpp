#include "control/igtl_message.hpp"

#include <chrono>
#include <cmath>
#include <cstring>

#include "control/igtl_bytes.hpp"
#include "core/error.hpp"

namespace mrnav::control::igtl {
namespace {

constexpr std::uint64_t kPolynomial = 0x42F0E1EBA9EA3693ull;

// Slicing-by-8 tables: t[0] is the classic byte table; t[k][i] is the CRC of byte i followed
// by k zero bytes, so eight input bytes fold into the CRC with eight lookups and no carry chain.
using CrcTables = std::array<std::array<std::uint64_t, 256>, 8>;

CrcTables crc_tables() {
  CrcTables t{};
  for (std::uint64_t i = 0; i < 256; ++i) {
    std::uint64_t c = i << 56;
    for (int b = 0; b < 8; ++b) c = (c & (1ull << 63)) ? (c << 1) ^ kPolynomial : c << 1;
    t[0][i] = c;
  }
  for (std::size_t k = 1; k < 8; ++k)
    for (std::size_t i = 0; i < 256; ++i) t[k][i] = (t[k - 1][i] << 8) ^ t[0][t[k - 1][i] >> 56];
  return t;
}

std::uint64_t load_be64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];  // compilers fuse this into one load and a bswap
  return v;
}

void check_name(const std::string& name, std::size_t size, const char* what) {
  if (name.size() > size) throw Error(ErrorCode::kInvalidInput, std::string("igtl header: ") + what + " \"" + name + "\" is longer than " + std::to_string(size) + " bytes");
  for (char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e)
      throw Error(ErrorCode::kInvalidInput, std::string("igtl header: ") + what + " has a non-printable byte");
}

}  // namespace

std::uint64_t crc64(std::span<const std::uint8_t> data, std::uint64_t crc) {
  static const CrcTables t = crc_tables();
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  for (; n >= 8; n -= 8, p += 8) {
    const std::uint64_t x = crc ^ load_be64(p);
    crc = t[7][x >> 56] ^ t[6][(x >> 48) & 0xff] ^ t[5][(x >> 40) & 0xff] ^ t[4][(x >> 32) & 0xff] ^
          t[3][(x >> 24) & 0xff] ^ t[2][(x >> 16) & 0xff] ^ t[1][(x >> 8) & 0xff] ^ t[0][x & 0xff];
  }
  for (; n > 0; --n, ++p) crc = t[0][((crc >> 56) ^ *p) & 0xff] ^ (crc << 8);
  return crc;
}

std::uint64_t timestamp_from_s(double s) {
  if (!std::isfinite(s) || s < 0.0) return 0;
  const double whole = std::floor(s);
  if (whole >= 4294967296.0) return 0;
  const auto frac = static_cast<std::uint64_t>(std::min((s - whole) * 4294967296.0, 4294967295.0));
  return (static_cast<std::uint64_t>(whole) << 32) | frac;
}

double timestamp_to_s(std::uint64_t t) { return static_cast<double>(t >> 32) + static_cast<double>(t & 0xffffffffull) / 4294967296.0; }

double wall_clock_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::array<std::uint8_t, kHeaderSize> encode_header(const Header& h) {
  check_name(h.type, kTypeSize, "type");
  check_name(h.device, kDeviceSize, "device name");
  std::array<std::uint8_t, kHeaderSize> out{};
  std::size_t pos = 0;
  auto put = [&](std::uint64_t v, int n) {
    for (int i = n - 1; i >= 0; --i) out[pos++] = static_cast<std::uint8_t>(v >> (8 * i));
  };
  auto put_name = [&](const std::string& s, std::size_t size) {
    for (std::size_t i = 0; i < size; ++i) out[pos++] = i < s.size() ? static_cast<std::uint8_t>(s[i]) : 0;
  };
  put(h.version, 2);
  put_name(h.type, kTypeSize);
  put_name(h.device, kDeviceSize);
  put(h.timestamp, 8);
  put(h.body_size, 8);
  put(h.crc, 8);
  return out;
}

Header decode_header(std::span<const std::uint8_t> bytes, const Limits& limits) {
  if (bytes.size() < kHeaderSize) throw Error(ErrorCode::kDataLoss, "igtl header: " + std::to_string(bytes.size()) + " bytes, 58 needed");
  ByteReader r(bytes.first(kHeaderSize), "igtl header");
  Header h;
  h.version = r.u16();
  if (h.version < 1 || h.version > 2) throw Error(ErrorCode::kInvalidInput, "igtl header: unknown version " + std::to_string(h.version));
  h.type = r.fixed_string(kTypeSize);
  h.device = r.fixed_string(kDeviceSize);
  check_name(h.type, kTypeSize, "type");
  check_name(h.device, kDeviceSize, "device name");
  if (h.type.empty()) throw Error(ErrorCode::kInvalidInput, "igtl header: empty type");
  h.timestamp = r.u64();
  h.body_size = r.u64();
  h.crc = r.u64();
  if (h.body_size > limits.max_body_bytes)
    throw Error(ErrorCode::kInvalidInput, "igtl header: " + h.type + " body of " + std::to_string(h.body_size) +
                                              " bytes exceeds the maximum of " + std::to_string(limits.max_body_bytes));
  return h;
}

Message decode_body(const Header& h, std::vector<std::uint8_t> body) {
  if (body.size() != h.body_size)
    throw Error(ErrorCode::kDataLoss, "igtl " + h.type + ": header says " + std::to_string(h.body_size) + " body bytes, got " + std::to_string(body.size()));
  if (crc64(body) != h.crc) throw Error(ErrorCode::kDataLoss, "igtl " + h.type + " \"" + h.device + "\": bad CRC");
  Message m{h, std::move(body)};
  if (h.version == 2) {  // OpenIGTLink 3's extended header: uint16 size, uint16 metadata header size, uint32 metadata size, uint32 id
    ByteReader r(m.body, "igtl " + h.type + " extended header");
    const std::uint64_t ext = r.u16(), meta_header = r.u16(), meta = r.u32();
    if (ext < 12 || ext + meta_header + meta > m.body.size())
      throw Error(ErrorCode::kDataLoss, "igtl " + h.type + ": extended header sizes do not fit the body");
    m.body = std::vector<std::uint8_t>(m.body.begin() + static_cast<std::ptrdiff_t>(ext),
                                       m.body.end() - static_cast<std::ptrdiff_t>(meta_header + meta));
  }
  return m;
}

std::vector<std::uint8_t> encode_message(const std::string& type, const std::string& device, std::span<const std::uint8_t> body,
                                         double timestamp_s, std::uint16_t version) {
  if (version != 1) throw Error(ErrorCode::kInvalidInput, "igtl: mrnav writes header version 1 only (2 carries OpenIGTLink 3's extended header)");
  Header h;
  h.version = version;
  h.type = type;
  h.device = device;
  h.timestamp = timestamp_from_s(timestamp_s);
  h.body_size = body.size();
  h.crc = crc64(body);
  const auto head = encode_header(h);
  std::vector<std::uint8_t> out;  // reserved, not sized: the bytes are written once, not zeroed first
  out.reserve(kHeaderSize + body.size());
  out.assign(head.begin(), head.end());
  if (!body.empty()) out.insert(out.end(), body.begin(), body.end());
  return out;
}

Message decode_message(std::span<const std::uint8_t> bytes, const Limits& limits) {
  const Header h = decode_header(bytes, limits);
  if (bytes.size() - kHeaderSize != h.body_size)
    throw Error(ErrorCode::kDataLoss, "igtl " + h.type + ": header says " + std::to_string(h.body_size) + " body bytes, " +
                                          std::to_string(bytes.size() - kHeaderSize) + " follow");
  return decode_body(h, std::vector<std::uint8_t>(bytes.begin() + kHeaderSize, bytes.end()));
}

}  // namespace mrnav::control::igtl

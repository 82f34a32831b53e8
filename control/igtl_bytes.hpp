#pragma once
// Big-endian byte writing and bounds-checked reading for the OpenIGTLink codec
// (network byte order throughout the protocol). A read past the end throws
// mrnav::Error(kDataLoss) naming `where`: a short body never reads out of bounds.

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace mrnav::control::igtl {

class ByteWriter {
 public:
  void u8(std::uint8_t v) { bytes_.push_back(v); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  // A fixed-size, NUL-padded field; longer text is an error (the protocol has no room for it).
  void fixed_string(const std::string& s, std::size_t size, const std::string& where) {
    if (s.size() > size) throw Error(ErrorCode::kInvalidInput, where + ": \"" + s + "\" is longer than " + std::to_string(size) + " bytes");
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    bytes_.insert(bytes_.end(), size - s.size(), 0);
  }
  void raw(std::span<const std::uint8_t> b) { bytes_.insert(bytes_.end(), b.begin(), b.end()); }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  void put(std::uint64_t v, int n) {
    for (int i = n - 1; i >= 0; --i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t> bytes_;
};

class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::string where) : bytes_(bytes), where_(std::move(where)) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(get(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get(4)); }
  std::uint64_t u64() { return get(8); }
  float f32() { return std::bit_cast<float>(u32()); }
  // Up to the first NUL of a fixed-size field.
  std::string fixed_string(std::size_t size) {
    const std::span<const std::uint8_t> f = take(size);
    std::size_t n = 0;
    while (n < size && f[n] != 0) ++n;
    return std::string(reinterpret_cast<const char*>(f.data()), n);
  }
  std::span<const std::uint8_t> take(std::size_t n) {
    need(n);
    const std::span<const std::uint8_t> s = bytes_.subspan(pos_, n);
    pos_ += n;
    return s;
  }
  std::size_t remaining() const { return bytes_.size() - pos_; }
  const std::string& where() const { return where_; }
  void need(std::size_t n) const {
    if (n > remaining())
      throw Error(ErrorCode::kDataLoss, where_ + ": body too short (" + std::to_string(remaining()) + " bytes left, " +
                                            std::to_string(n) + " needed)");
  }

 private:
  std::uint64_t get(int n) {
    const std::span<const std::uint8_t> s = take(static_cast<std::size_t>(n));
    std::uint64_t v = 0;
    for (std::uint8_t b : s) v = (v << 8) | b;
    return v;
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
  std::string where_;
};

}  // namespace mrnav::control::igtl

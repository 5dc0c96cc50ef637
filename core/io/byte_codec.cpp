#include "core/io/byte_codec.h"

#include <array>
#include <cstring>

#include "core/error.h"

namespace facecap::io {
namespace {

constexpr std::array<std::uint32_t, 256> MakeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t crc = i;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ ((crc & 1u) ? 0x82F63B78u : 0u);
    table[i] = crc;
  }
  return table;
}
constexpr auto kCrcTable = MakeCrcTable();

}  // namespace

std::uint32_t Crc32c(std::string_view bytes, std::uint32_t crc) {
  crc = ~crc;
  for (unsigned char c : bytes) crc = kCrcTable[(crc ^ c) & 0xffu] ^ (crc >> 8);
  return ~crc;
}

void PutU32(std::string& out, std::uint32_t v) {
  const char b[4] = {static_cast<char>(v), static_cast<char>(v >> 8), static_cast<char>(v >> 16), static_cast<char>(v >> 24)};
  out.append(b, 4);
}

void PutU64(std::string& out, std::uint64_t v) {
  PutU32(out, static_cast<std::uint32_t>(v));
  PutU32(out, static_cast<std::uint32_t>(v >> 32));
}

void PutI64(std::string& out, std::int64_t v) { PutU64(out, static_cast<std::uint64_t>(v)); }

void PutF32(std::string& out, float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, 4);
  PutU32(out, bits);
}

void PutF64(std::string& out, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, 8);
  PutU64(out, bits);
}

void PutCount(std::string& out, std::size_t n) {
  // A vector this large cannot be stored faithfully; it is a programming error upstream.
  FACECAP_CHECK(n <= 0xffffffffu);
  PutU32(out, static_cast<std::uint32_t>(n));
}

void PutString(std::string& out, std::string_view text) {
  PutCount(out, text.size());
  out += text;
}

void PutFloats(std::string& out, const std::vector<float>& values) {
  PutCount(out, values.size());
  for (float v : values) PutF32(out, v);
}

std::uint32_t GetU32(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8 |
         static_cast<std::uint32_t>(b[2]) << 16 | static_cast<std::uint32_t>(b[3]) << 24;
}

bool ByteCursor::U32(std::uint32_t& v) {
  if (remaining() < 4) return false;
  v = GetU32(bytes_.data() + pos_);
  pos_ += 4;
  return true;
}

bool ByteCursor::I32(int& v) {
  std::uint32_t u = 0;
  if (!U32(u)) return false;
  v = static_cast<std::int32_t>(u);
  return true;
}

bool ByteCursor::U64(std::uint64_t& v) {
  std::uint32_t lo = 0, hi = 0;
  if (!U32(lo) || !U32(hi)) return false;
  v = static_cast<std::uint64_t>(hi) << 32 | lo;
  return true;
}

bool ByteCursor::I64(std::int64_t& v) {
  std::uint64_t u = 0;
  if (!U64(u)) return false;
  v = static_cast<std::int64_t>(u);
  return true;
}

bool ByteCursor::F32(float& v) {
  std::uint32_t bits = 0;
  if (!U32(bits)) return false;
  std::memcpy(&v, &bits, 4);
  return true;
}

bool ByteCursor::F64(double& v) {
  std::uint64_t bits = 0;
  if (!U64(bits)) return false;
  std::memcpy(&v, &bits, 8);
  return true;
}

bool ByteCursor::Byte(std::uint8_t& v) {
  if (remaining() < 1) return false;
  v = static_cast<std::uint8_t>(bytes_[pos_++]);
  return true;
}

bool ByteCursor::Floats(std::vector<float>& values) {
  std::uint32_t n = 0;
  if (!Count(n, 4)) return false;
  values.resize(n);
  for (auto& v : values) F32(v);
  return true;
}

bool ByteCursor::String(std::string& text) {
  std::uint32_t n = 0;
  return U32(n) && Bytes(text, n);
}

bool ByteCursor::Bytes(std::string& text, std::size_t n) {
  if (remaining() < n) return false;
  text.assign(bytes_.data() + pos_, n);
  pos_ += n;
  return true;
}

}  // namespace facecap::io

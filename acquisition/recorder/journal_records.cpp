#include "acquisition/recorder/journal_records.h"

#include <array>
#include <cstring>

namespace facecap::acq {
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

namespace journal_records {

// Little-endian encoding, independent of the host's byte order.
void PutU32(std::string& out, std::uint32_t v) {
  const char b[4] = {static_cast<char>(v), static_cast<char>(v >> 8), static_cast<char>(v >> 16), static_cast<char>(v >> 24)};
  out.append(b, 4);
}
void PutU64(std::string& out, std::uint64_t v) {
  PutU32(out, static_cast<std::uint32_t>(v));
  PutU32(out, static_cast<std::uint32_t>(v >> 32));
}
void PutF32(std::string& out, float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, 4);
  PutU32(out, bits);
}
void PutCount(std::string& out, std::size_t n) {
  // A vector this large cannot be journalled faithfully; it is a programming error upstream.
  FACECAP_CHECK(n <= 0xffffffffu);
  PutU32(out, static_cast<std::uint32_t>(n));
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

bool Cursor::U32(std::uint32_t& v) {
  if (remaining() < 4) return false;
  v = GetU32(bytes_.data() + pos_);
  pos_ += 4;
  return true;
}

bool Cursor::U64(std::uint64_t& v) {
  std::uint32_t lo = 0, hi = 0;
  if (!U32(lo) || !U32(hi)) return false;
  v = static_cast<std::uint64_t>(hi) << 32 | lo;
  return true;
}

bool Cursor::I64(std::int64_t& v) {
  std::uint64_t u = 0;
  if (!U64(u)) return false;
  v = static_cast<std::int64_t>(u);
  return true;
}

bool Cursor::F32(float& v) {
  std::uint32_t bits = 0;
  if (!U32(bits)) return false;
  std::memcpy(&v, &bits, 4);
  return true;
}

bool Cursor::Floats(std::vector<float>& values) {
  std::uint32_t n = 0;
  if (!Count(n, 4)) return false;
  values.resize(n);
  for (auto& v : values) F32(v);
  return true;
}

bool Cursor::Bytes(std::string& text, std::size_t n) {
  if (remaining() < n) return false;
  text.assign(bytes_.data() + pos_, n);
  pos_ += n;
  return true;
}

void EncodeFrame(const Frame& frame, std::string& out) {
  PutU32(out, frame.frame_number);
  PutU64(out, static_cast<std::uint64_t>(frame.timestamp_us));
  PutU64(out, static_cast<std::uint64_t>(frame.received_ns));
  PutFloats(out, frame.positions);
  PutFloats(out, frame.residuals);
  PutCount(out, frame.unlabelled.size());
  for (const auto& p : frame.unlabelled) {
    PutF32(out, p.x);
    PutF32(out, p.y);
    PutF32(out, p.z);
    PutF32(out, p.residual);
    PutU32(out, p.id);
  }
  PutCount(out, frame.analog.size());
  for (const auto& block : frame.analog) {
    PutU32(out, block.device_id);
    PutU32(out, block.first_sample);
    PutU32(out, block.channel_count);
    PutU32(out, block.samples_per_channel);
    PutFloats(out, block.samples);
  }
  PutCount(out, frame.timecodes.size());
  for (const auto& tc : frame.timecodes) {
    PutU32(out, static_cast<std::uint32_t>(tc.kind));
    PutU32(out, tc.hi);
    PutU32(out, tc.lo);
  }
}

bool DecodeFrame(std::string_view payload, Frame& frame) {
  Cursor in(payload);
  std::uint32_t n = 0;
  if (!in.U32(frame.frame_number) || !in.I64(frame.timestamp_us) || !in.I64(frame.received_ns)) return false;
  if (!in.Floats(frame.positions) || !in.Floats(frame.residuals)) return false;
  if (!in.Count(n, 20)) return false;
  frame.unlabelled.resize(n);
  for (auto& p : frame.unlabelled)
    if (!in.F32(p.x) || !in.F32(p.y) || !in.F32(p.z) || !in.F32(p.residual) || !in.U32(p.id)) return false;
  if (!in.Count(n, 20)) return false;
  frame.analog.resize(n);
  for (auto& block : frame.analog)
    if (!in.U32(block.device_id) || !in.U32(block.first_sample) || !in.U32(block.channel_count) ||
        !in.U32(block.samples_per_channel) || !in.Floats(block.samples))
      return false;
  if (!in.Count(n, 12)) return false;
  frame.timecodes.resize(n);
  for (auto& tc : frame.timecodes) {
    std::uint32_t kind = 0;
    if (!in.U32(kind) || !in.U32(tc.hi) || !in.U32(tc.lo)) return false;
    tc.kind = static_cast<Timecode::Kind>(kind);
  }
  return in.remaining() == 0;
}

void EncodeEvent(const SourceEvent& event, std::string& out) {
  PutU32(out, static_cast<std::uint32_t>(event.kind));
  PutU64(out, static_cast<std::uint64_t>(event.received_ns));
  PutCount(out, event.text.size());
  out += event.text;
}

bool DecodeEvent(std::string_view payload, SourceEvent& event) {
  Cursor in(payload);
  std::uint32_t kind = 0, n = 0;
  if (!in.U32(kind) || kind > static_cast<std::uint32_t>(SourceEvent::Kind::kOther)) return false;
  event.kind = static_cast<SourceEvent::Kind>(kind);
  return in.I64(event.received_ns) && in.Count(n, 1) && in.Bytes(event.text, n) && in.remaining() == 0;
}

void EncodeAudio(const AudioBlock& block, std::string& out) {
  FACECAP_CHECK(block.channels > 0 && static_cast<std::uint32_t>(block.channels) <= kMaxAudioChannels);
  PutU64(out, block.first_sample);
  PutU64(out, static_cast<std::uint64_t>(block.host_ns));
  PutU32(out, static_cast<std::uint32_t>(block.channels));
  PutCount(out, static_cast<std::size_t>(block.frames()));
  // Whole frames only: a trailing partial frame cannot be placed.
  const std::size_t floats = static_cast<std::size_t>(block.frames()) * static_cast<std::size_t>(block.channels);
  for (std::size_t i = 0; i < floats; ++i) PutF32(out, block.samples[i]);
}

bool DecodeAudio(std::string_view payload, AudioBlock& block) {
  Cursor in(payload);
  std::uint32_t channels = 0, frames = 0;
  if (!in.U64(block.first_sample) || !in.I64(block.host_ns) || !in.U32(channels)) return false;
  if (channels == 0 || channels > kMaxAudioChannels || !in.Count(frames, 4u * channels)) return false;
  block.channels = static_cast<int>(channels);
  block.samples.resize(static_cast<std::size_t>(frames) * channels);
  for (float& v : block.samples) in.F32(v);
  return in.remaining() == 0;
}

}  // namespace journal_records
}  // namespace facecap::acq

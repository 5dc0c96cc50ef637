#include "acquisition/usb/usb_framing.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "core/error.h"

namespace facecap::acq::usb {
namespace {

constexpr std::size_t kDescriptionFixedBytes = 16;
constexpr std::size_t kFrameFixedBytes = 24;
constexpr std::size_t kEventFixedBytes = 9;

// Little-endian writer; the protocol fixes the byte order so a microcontroller of either
// endianness can implement it.
class Writer {
 public:
  void U8(std::uint8_t v) { bytes_.push_back(v); }
  void U16(std::uint16_t v) {
    U8(static_cast<std::uint8_t>(v));
    U8(static_cast<std::uint8_t>(v >> 8));
  }
  void U32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void U64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void F32(float v) { U32(std::bit_cast<std::uint32_t>(v)); }
  void Text(const std::string& s) { bytes_.insert(bytes_.end(), s.begin(), s.end()); }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

// Bounds-checked little-endian reader over a payload.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  std::size_t remaining() const { return bytes_.size() - at_; }
  std::uint8_t U8() { return bytes_[at_++]; }
  std::uint16_t U16() {
    const auto v = static_cast<std::uint16_t>(bytes_[at_] | bytes_[at_ + 1] << 8);
    at_ += 2;
    return v;
  }
  std::uint32_t U32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(bytes_[at_ + i]) << (8 * i);
    at_ += 4;
    return v;
  }
  std::uint64_t U64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(bytes_[at_ + i]) << (8 * i);
    at_ += 8;
    return v;
  }
  float F32() { return std::bit_cast<float>(U32()); }
  // A NUL-terminated string; false when no NUL is left.
  bool CString(std::string& out) {
    const auto begin = bytes_.begin() + static_cast<std::ptrdiff_t>(at_);
    const auto nul = std::find(begin, bytes_.end(), std::uint8_t{0});
    if (nul == bytes_.end()) return false;
    out.assign(begin, nul);
    at_ = static_cast<std::size_t>(nul - bytes_.begin()) + 1;
    return true;
  }
  std::string Rest() {
    std::string s(bytes_.begin() + static_cast<std::ptrdiff_t>(at_), bytes_.end());
    at_ = bytes_.size();
    return s;
  }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 0;
};

bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

bool KnownType(std::uint8_t type) {
  return type == static_cast<std::uint8_t>(RecordType::kDescription) ||
         type == static_cast<std::uint8_t>(RecordType::kFrame) ||
         type == static_cast<std::uint8_t>(RecordType::kEvent) ||
         type == static_cast<std::uint8_t>(RecordType::kCommand);
}

}  // namespace

const char* ToString(RecordType type) {
  switch (type) {
    case RecordType::kDescription: return "description";
    case RecordType::kFrame: return "frame";
    case RecordType::kEvent: return "event";
    case RecordType::kCommand: return "command";
  }
  return "?";
}

std::uint16_t Crc16CcittFalse(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  // Bitwise: frames are small and this keeps the reference implementation obvious for firmware
  // authors reading along.
  for (const std::uint8_t byte : bytes) {
    crc = static_cast<std::uint16_t>(crc ^ (static_cast<std::uint16_t>(byte) << 8));
    for (int bit = 0; bit < 8; ++bit)
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

std::vector<std::uint8_t> EncodeRecord(RecordType type, std::span<const std::uint8_t> payload) {
  if (payload.size() > kMaxPayloadBytes)
    throw Error("USB record payload of " + std::to_string(payload.size()) + " bytes exceeds the " +
                std::to_string(kMaxPayloadBytes) + "-byte maximum; send fewer markers or analog samples per frame");
  Writer w;
  w.U16(kMagic);
  w.U8(kProtocolVersion);
  w.U8(static_cast<std::uint8_t>(type));
  w.U16(static_cast<std::uint16_t>(payload.size()));
  auto& bytes = w.bytes();
  bytes.insert(bytes.end(), payload.begin(), payload.end());
  w.U16(Crc16CcittFalse(bytes));
  return std::move(bytes);
}

std::vector<std::uint8_t> EncodeDescription(const DescriptionRecord& d) {
  if (d.marker_names.size() > kMaxMarkers) throw Error("USB description: more than 1024 markers");
  if (d.analog_names.size() > kMaxAnalogChannels) throw Error("USB description: more than 256 analog channels");
  Writer w;
  w.F32(d.rate_hz);
  w.F32(d.analog_rate_hz);
  w.U16(static_cast<std::uint16_t>(d.marker_names.size()));
  w.U16(static_cast<std::uint16_t>(d.analog_names.size()));
  w.U16(d.unlabelled ? 1 : 0);
  w.U16(0);
  for (const auto* names : {&d.marker_names, &d.analog_names})
    for (const std::string& name : *names) {
      // An embedded NUL would split one name into two on the other side.
      w.Text(name.substr(0, name.find('\0')));
      w.U8(0);
    }
  return EncodeRecord(RecordType::kDescription, w.bytes());
}

std::vector<std::uint8_t> EncodeFrame(const FrameRecord& f) {
  if (f.positions.size() % 3 != 0) throw Error("USB frame: positions must hold 3 floats per marker");
  if (f.marker_count() > kMaxMarkers) throw Error("USB frame: more than 1024 markers");
  if (f.analog_channel_count > kMaxAnalogChannels) throw Error("USB frame: more than 256 analog channels");
  if (f.analog.size() != std::size_t{f.analog_channel_count} * f.samples_per_channel)
    throw Error("USB frame: analog holds " + std::to_string(f.analog.size()) + " samples, expected channels × samples");
  Writer w;
  w.U32(f.frame_number);
  w.U64(f.timestamp_us);
  w.U32(f.analog_first_sample);
  w.U16(static_cast<std::uint16_t>(f.marker_count()));
  w.U16(f.analog_channel_count);
  w.U16(f.samples_per_channel);
  w.U16(0);
  for (const float v : f.positions) w.F32(v);
  for (const float v : f.analog) w.F32(v);
  return EncodeRecord(RecordType::kFrame, w.bytes());
}

std::vector<std::uint8_t> EncodeEvent(const EventRecord& e) {
  Writer w;
  w.U64(e.timestamp_us);
  w.U8(static_cast<std::uint8_t>(e.kind));
  w.Text(e.text);
  return EncodeRecord(RecordType::kEvent, w.bytes());
}

std::vector<std::uint8_t> EncodeCommand(Command command) {
  const std::uint8_t payload[1] = {static_cast<std::uint8_t>(command)};
  return EncodeRecord(RecordType::kCommand, payload);
}

std::optional<DescriptionRecord> DecodeDescription(std::span<const std::uint8_t> payload, std::string* error) {
  if (payload.size() < kDescriptionFixedBytes) {
    Fail(error, "description payload of " + std::to_string(payload.size()) + " bytes is shorter than 16");
    return std::nullopt;
  }
  Reader r(payload);
  DescriptionRecord d;
  d.rate_hz = r.F32();
  d.analog_rate_hz = r.F32();
  const std::size_t markers = r.U16(), channels = r.U16();
  d.unlabelled = (r.U16() & 1) != 0;
  r.U16();
  if (markers > kMaxMarkers || channels > kMaxAnalogChannels) {
    Fail(error, "description declares " + std::to_string(markers) + " markers and " + std::to_string(channels) +
                    " analog channels (max 1024 and 256)");
    return std::nullopt;
  }
  // Every name takes at least its NUL, so the counts must fit what is left before reserving.
  if (markers + channels > r.remaining()) {
    Fail(error, "description names run past the end of the payload");
    return std::nullopt;
  }
  d.marker_names.resize(markers);
  d.analog_names.resize(channels);
  for (auto* names : {&d.marker_names, &d.analog_names})
    for (std::string& name : *names)
      if (!r.CString(name)) {
        Fail(error, "description names run past the end of the payload");
        return std::nullopt;
      }
  if (!(d.rate_hz > 0.0f) || !(d.analog_rate_hz >= 0.0f)) {
    Fail(error, "description rate " + std::to_string(d.rate_hz) + " Hz must be > 0 (analog >= 0)");
    return std::nullopt;
  }
  return d;
}

std::optional<FrameRecord> DecodeFrame(std::span<const std::uint8_t> payload, std::string* error) {
  if (payload.size() < kFrameFixedBytes) {
    Fail(error, "frame payload of " + std::to_string(payload.size()) + " bytes is shorter than 24");
    return std::nullopt;
  }
  Reader r(payload);
  FrameRecord f;
  f.frame_number = r.U32();
  f.timestamp_us = r.U64();
  f.analog_first_sample = r.U32();
  const std::size_t markers = r.U16();
  f.analog_channel_count = r.U16();
  f.samples_per_channel = r.U16();
  r.U16();
  const std::size_t analog = std::size_t{f.analog_channel_count} * f.samples_per_channel;
  const std::size_t expected = kFrameFixedBytes + 12 * markers + 4 * analog;
  if (markers > kMaxMarkers || f.analog_channel_count > kMaxAnalogChannels || expected != payload.size()) {
    Fail(error, "frame of " + std::to_string(markers) + " markers and " + std::to_string(analog) +
                    " analog samples needs " + std::to_string(expected) + " bytes, payload has " +
                    std::to_string(payload.size()));
    return std::nullopt;
  }
  f.positions.resize(3 * markers);
  for (float& v : f.positions) v = r.F32();
  f.analog.resize(analog);
  for (float& v : f.analog) v = r.F32();
  return f;
}

std::optional<EventRecord> DecodeEvent(std::span<const std::uint8_t> payload, std::string* error) {
  if (payload.size() < kEventFixedBytes) {
    Fail(error, "event payload of " + std::to_string(payload.size()) + " bytes is shorter than 9");
    return std::nullopt;
  }
  Reader r(payload);
  EventRecord e;
  e.timestamp_us = r.U64();
  const std::uint8_t kind = r.U8();
  // Unknown kinds stay readable as kOther: a newer device should not break an older host.
  e.kind = kind <= 2 ? static_cast<EventKind>(kind) : EventKind::kOther;
  e.text = r.Rest();
  return e;
}

std::optional<Command> DecodeCommand(std::span<const std::uint8_t> payload, std::string* error) {
  if (payload.size() != 1 || payload[0] < 1 || payload[0] > 3) {
    Fail(error, "command payload must be one byte 1..3");
    return std::nullopt;
  }
  return static_cast<Command>(payload[0]);
}

// --- FrameParser ----------------------------------------------------------------------------

FrameParser::FrameParser(std::size_t max_payload_bytes)
    : max_payload_bytes_(std::min(max_payload_bytes, std::size_t{0xFFFF})) {}

void FrameParser::Feed(std::span<const std::uint8_t> bytes) {
  Compact();
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

void FrameParser::Reset() {
  buffer_.clear();
  start_ = 0;
}

void FrameParser::Compact() {
  if (start_ == 0) return;
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
  start_ = 0;
}

std::optional<RawRecord> FrameParser::Next() {
  constexpr std::uint8_t kMagicLo = kMagic & 0xff, kMagicHi = kMagic >> 8;
  while (true) {
    // Scan for the magic; a lone trailing 0x57 may be the first half of the next one.
    std::size_t at = start_;
    while (at + 1 < buffer_.size() && !(buffer_[at] == kMagicLo && buffer_[at + 1] == kMagicHi)) ++at;
    if (at + 1 >= buffer_.size() && at < buffer_.size() && buffer_[at] != kMagicLo) ++at;
    stats_.skipped_bytes += at - start_;
    start_ = at;
    if (buffer_.size() - start_ < kHeaderBytes) return std::nullopt;

    const std::uint8_t* h = buffer_.data() + start_;
    const std::uint8_t version = h[2], type = h[3];
    const std::size_t length = h[4] | std::size_t{h[5]} << 8;
    if (version != kProtocolVersion || !KnownType(type) || length > max_payload_bytes_) {
      // Most likely 0x57 0xFA inside a payload: step past this magic and look again.
      ++stats_.header_errors;
      ++stats_.skipped_bytes;
      ++start_;
      continue;
    }
    const std::size_t total = kHeaderBytes + length + kCrcBytes;
    if (buffer_.size() - start_ < total) return std::nullopt;
    const std::uint16_t crc = Crc16CcittFalse(std::span(h, kHeaderBytes + length));
    const std::uint16_t sent = static_cast<std::uint16_t>(h[kHeaderBytes + length] | h[kHeaderBytes + length + 1] << 8);
    if (crc != sent) {
      // The real next record may begin inside this one (e.g. a dropped byte shortened it), so
      // resume the scan one byte on rather than after the whole declared length.
      ++stats_.crc_errors;
      ++stats_.skipped_bytes;
      ++start_;
      continue;
    }
    RawRecord record;
    record.type = static_cast<RecordType>(type);
    record.payload.assign(h + kHeaderBytes, h + kHeaderBytes + length);
    start_ += total;
    ++stats_.records;
    return record;
  }
}

}  // namespace facecap::acq::usb

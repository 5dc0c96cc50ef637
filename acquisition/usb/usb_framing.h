#pragma once
// The facecap USB framing (docs/usb-protocol.md): little-endian records
//   u16 magic 0xFA57 | u8 version 1 | u8 type | u16 payload_length | payload | u16 CRC-16/CCITT-FALSE
// with the CRC over header and payload. Encoders build whole records; FrameParser takes the byte
// stream in arbitrary pieces (USB transfers split and merge records freely), and resynchronises by
// scanning for the next magic after a CRC or header error, counting what it threw away.
//
// Nothing here throws on device input: decoders return nullopt and say why. Encoders throw
// facecap::Error only when asked to encode something the format cannot hold (too many markers).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace facecap::acq::usb {

inline constexpr std::uint16_t kMagic = 0xFA57;
inline constexpr std::uint8_t kProtocolVersion = 1;
inline constexpr std::size_t kHeaderBytes = 6;  // magic, version, type, payload_length
inline constexpr std::size_t kCrcBytes = 2;
// Largest payload a conforming device sends; bounds the parser's memory and what a garbled
// length field can make it wait for.
inline constexpr std::size_t kMaxPayloadBytes = 16384;
inline constexpr std::size_t kMaxRecordBytes = kHeaderBytes + kMaxPayloadBytes + kCrcBytes;
inline constexpr std::size_t kMaxMarkers = 1024;
inline constexpr std::size_t kMaxAnalogChannels = 256;

enum class RecordType : std::uint8_t {
  kDescription = 1,  // device → host: what the stream holds
  kFrame = 2,        // device → host: one tracker frame
  kEvent = 3,        // device → host: capture started/stopped, text
  kCommand = 16,     // host → device (bulk OUT)
};
const char* ToString(RecordType type);

enum class Command : std::uint8_t { kStartStreaming = 1, kStopStreaming = 2, kSendDescription = 3 };

// Payload of a kDescription record.
struct DescriptionRecord {
  float rate_hz = 0.0f;
  float analog_rate_hz = 0.0f;  // 0 when there are no analog channels
  bool unlabelled = false;      // marker "names" are then empty and positions are just points
  std::vector<std::string> marker_names;
  std::vector<std::string> analog_names;
  bool operator==(const DescriptionRecord&) const = default;
};

// Payload of a kFrame record.
struct FrameRecord {
  std::uint32_t frame_number = 0;
  std::uint64_t timestamp_us = 0;           // device clock
  std::uint32_t analog_first_sample = 0;    // device's running analog sample number
  std::uint16_t analog_channel_count = 0;
  std::uint16_t samples_per_channel = 0;
  std::vector<float> positions;             // 3 per marker, mm, NaN = missing
  std::vector<float> analog;                // channel-major, channel_count × samples_per_channel
  std::size_t marker_count() const { return positions.size() / 3; }
};

enum class EventKind : std::uint8_t { kOther = 0, kCaptureStarted = 1, kCaptureStopped = 2 };

// Payload of a kEvent record.
struct EventRecord {
  std::uint64_t timestamp_us = 0;
  EventKind kind = EventKind::kOther;
  std::string text;  // UTF-8
};

// A record as the parser found it (CRC already verified).
struct RawRecord {
  RecordType type = RecordType::kFrame;
  std::vector<std::uint8_t> payload;
};

// CRC-16/CCITT-FALSE: polynomial 0x1021, initial 0xFFFF, no reflection, no final xor
// ("123456789" → 0x29B1). `crc` continues a running value.
std::uint16_t Crc16CcittFalse(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);

// Whole records (header + payload + CRC). Throw Error when the payload exceeds kMaxPayloadBytes
// or a count exceeds its maximum (kMaxMarkers, kMaxAnalogChannels, u16 fields).
std::vector<std::uint8_t> EncodeRecord(RecordType type, std::span<const std::uint8_t> payload);
std::vector<std::uint8_t> EncodeDescription(const DescriptionRecord& description);
std::vector<std::uint8_t> EncodeFrame(const FrameRecord& frame);
std::vector<std::uint8_t> EncodeEvent(const EventRecord& event);
std::vector<std::uint8_t> EncodeCommand(Command command);

// Payload decoders: nullopt (and *error set, when given) for a payload that does not follow the
// record's layout. Counts are checked against the payload length before anything is allocated.
std::optional<DescriptionRecord> DecodeDescription(std::span<const std::uint8_t> payload, std::string* error = nullptr);
std::optional<FrameRecord> DecodeFrame(std::span<const std::uint8_t> payload, std::string* error = nullptr);
std::optional<EventRecord> DecodeEvent(std::span<const std::uint8_t> payload, std::string* error = nullptr);
std::optional<Command> DecodeCommand(std::span<const std::uint8_t> payload, std::string* error = nullptr);

struct ParserStats {
  std::uint64_t records = 0;        // complete records with a good CRC
  std::uint64_t crc_errors = 0;     // records whose CRC did not match (then resync)
  std::uint64_t header_errors = 0;  // a magic with an unknown version/type or a length over the maximum
  std::uint64_t skipped_bytes = 0;  // bytes discarded while looking for a magic
};

// Incremental parser. Feed() any split of the stream; Next() returns complete records in order.
// Memory stays bounded: the buffer holds at most one partial record plus the last Feed().
class FrameParser {
 public:
  explicit FrameParser(std::size_t max_payload_bytes = kMaxPayloadBytes);
  void Feed(std::span<const std::uint8_t> bytes);
  std::optional<RawRecord> Next();
  // Drops any partial record (after a reconnect the rest of it will never come). Keeps stats.
  void Reset();
  const ParserStats& stats() const { return stats_; }
  std::size_t buffered_bytes() const { return buffer_.size() - start_; }

 private:
  void Compact();
  std::size_t max_payload_bytes_;
  std::vector<std::uint8_t> buffer_;
  std::size_t start_ = 0;  // first unconsumed byte
  ParserStats stats_;
};

}  // namespace facecap::acq::usb

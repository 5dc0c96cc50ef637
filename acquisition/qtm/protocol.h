#pragma once
// The Qualisys QTM real-time (RT) protocol, little-endian flavour (port 22223), as the official
// C++/Python SDKs speak it (protocol versions 1.23–1.28). This file is the codec only: packet
// framing, strings, events, Data-packet components <-> acq::Frame, the StreamFrames component list
// and UDP discovery. Sockets live in qtm_client.cpp / tracker_server.cpp.
//
// Contracts:
// - Every decoder takes untrusted bytes: every size and count is checked against the bytes that
//   remain before anything is allocated (count <= remaining / item size, so no product of two
//   counts can wrap around), and anything that does not add up throws ProtocolError (a
//   FormatError of the "QTM RT stream") naming the byte offset (from the start of the
//   stream/packet as documented per function). Decoders never read out of bounds and never
//   allocate more than the input's size allows.
// - Encoders produce exactly the layouts in FACTS.md §1 (all integers little-endian except the
//   big-endian ports of discovery).
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "acquisition/frame.h"
#include "core/error.h"

namespace facecap::acq::qtm {

// ASCII lower case: RT commands, parameter names and settings tags are case-insensitive.
std::string Lower(std::string_view text);

inline constexpr std::uint16_t kBasePort = 22222;       // legacy v1.0 port; the SDK adds 1 for LE
inline constexpr std::uint16_t kLittleEndianPort = 22223;  // command/data, little-endian
inline constexpr std::uint16_t kDiscoveryPort = 22226;   // UDP
inline constexpr std::size_t kHeaderBytes = 8;           // u32 size (incl. header), u32 type
// Largest packet either side accepts. A C3D file of a long take is the biggest legitimate packet;
// 16 MiB holds ~10 min of 29 markers at 60 Hz, anything larger is treated as a lying size.
inline constexpr std::size_t kMaxPacketBytes = 16u << 20;
inline constexpr int kMaxVersionMinor = 28;  // protocol 1.28 down to 1.23 are supported
inline constexpr int kMinVersionMinor = 23;
inline constexpr int kMaxClients = 10;

enum class PacketType : std::uint32_t {
  kError = 0, kCommand = 1, kXml = 2, kData = 3, kNoMoreData = 4, kC3dFile = 5, kEvent = 6,
  kDiscover = 7, kQtmFile = 8,
};
const char* ToString(PacketType type);

enum class ComponentType : std::uint32_t {
  k3d = 1, k3dNoLabels = 2, kAnalog = 3, kForce = 4, k6d = 5, k6dEuler = 6, k2d = 7, k2dLin = 8,
  k3dRes = 9, k3dNoLabelsRes = 10, k6dRes = 11, k6dEulerRes = 12, kAnalogSingle = 13, kImage = 14,
  kForceSingle = 15, kGazeVector = 16, kTimecode = 17, kSkeleton = 18, kEyeTracker = 19,
};
// The StreamFrames/GetCurrentFrame spelling ("3DRes", "Analog", …).
const char* ToString(ComponentType type);
// True for the components this codec encodes (3D, 3DNoLabels, 3DRes, 3DNoLabelsRes, Analog,
// AnalogSingle, Timecode); the others are only named. AnalogSingle is not decoded (skipped).
bool IsSupported(ComponentType type);

enum class EventId : std::uint8_t {
  kConnected = 1, kConnectionClosed = 2, kCaptureStarted = 3, kCaptureStopped = 4,
  kCalibrationStarted = 6, kCalibrationStopped = 7, kRtFromFileStarted = 8, kRtFromFileStopped = 9,
  kWaitingForTrigger = 10, kCameraSettingsChanged = 11, kQtmShuttingDown = 12, kCaptureSaved = 13,
  kTrigger = 16,
};
const char* ToString(EventId id);  // "CaptureStarted", …; "Event <n>" for ids not listed

// Bytes that break the protocol. `offset` is where in the stream (or packet) the problem is. A
// FormatError whose file is "QTM RT stream": "QTM RT stream at byte 24: <what>".
class ProtocolError : public FormatError {
 public:
  ProtocolError(const std::string& what, std::uint64_t offset);
  std::uint64_t offset() const { return offset_; }

 private:
  std::uint64_t offset_;
};

struct Packet {
  PacketType type = PacketType::kCommand;
  std::string payload;         // the bytes after the 8-byte header
  std::uint64_t offset = 0;    // stream offset of the packet's first byte (for error messages)
  // The payload as a string up to its first NUL (command replies, errors, XML).
  std::string_view Text() const;
};

// Header + payload. Throws ProtocolError when the result would exceed kMaxPacketBytes.
std::string EncodePacket(PacketType type, std::string_view payload);
// Header + text + NUL (commands, replies, errors, XML).
std::string EncodeString(PacketType type, std::string_view text);
inline std::string EncodeCommand(std::string_view text) { return EncodeString(PacketType::kCommand, text); }
inline std::string EncodeError(std::string_view text) { return EncodeString(PacketType::kError, text); }
// 9 bytes: size 9, type 6, the event byte.
std::string EncodeEvent(EventId id);
// The event byte of an Event packet; throws ProtocolError unless the payload is exactly 1 byte.
std::uint8_t DecodeEvent(const Packet& packet);

// Splits a byte stream into packets. Feed() what the socket gave, then call Next() until it
// returns nullopt. Next() throws ProtocolError (with the stream offset of the bad header) for a
// size < 8 or > max_bytes, or an unknown packet type; the reader is then unusable (the
// connection must be closed: framing is lost).
class PacketReader {
 public:
  explicit PacketReader(std::size_t max_bytes = kMaxPacketBytes) : max_bytes_(max_bytes) {}
  void Feed(const void* data, std::size_t size);
  std::optional<Packet> Next();
  std::uint64_t stream_offset() const { return consumed_; }  // bytes handed out as packets
  std::size_t buffered() const { return buffer_.size() - start_; }

 private:
  std::string buffer_;
  std::size_t start_ = 0;
  std::uint64_t consumed_ = 0;
  std::size_t max_bytes_;
};

// One requested component: its type and, for Analog/AnalogSingle, the channels asked for.
struct ComponentRequest {
  ComponentType type = ComponentType::k3d;
  // 1-based channel numbers, ascending and unique ("Analog:1,2,3-6,16"); empty = every channel.
  // Channels are numbered across devices in device-id order (device 1's channels first), as
  // `GetParameters Analog` lists them.
  std::vector<std::uint32_t> channels;
  bool operator==(const ComponentRequest&) const = default;
};

// StreamFrames / GetCurrentFrame component list, e.g. "3DRes Analog:1,2,3-6 Timecode". Tokens are
// case-insensitive. Throws ProtocolError(offset = token index) for an unknown token, an empty
// list, or a channel list that is not comma-separated numbers >= 1 and ranges a-b with a <= b
// (at most kMaxChannelSelection channels).
inline constexpr std::size_t kMaxChannelSelection = 4096;
std::vector<ComponentRequest> ParseComponentRequests(std::string_view text);
// The types alone (channel lists are parsed and dropped).
std::vector<ComponentType> ParseComponentList(std::string_view text);

// What a server knows about its analog devices beyond one frame's samples: every device of the
// stream (in id order) with one value per channel — the latest sample that channel has had (NaN
// before its first). It numbers channels for selection and is what AnalogSingle sends.
struct AnalogSnapshot {
  std::vector<AnalogBlock> latest;  // samples_per_channel = 1
};

// Data packet (type 3). `components` lists what to include, in order; unsupported types are
// skipped. An Analog component is left out when no block has samples (devices with 0 samples
// are never sent); a Timecode component is left out when the frame has none.
// 3D/3DRes send positions (3 floats per labelled marker) and residuals (−1 when absent);
// 3DNoLabels/3DNoLabelsRes send frame.unlabelled.
// Analog with a channel list sends only those channels (a device with none of them is left out);
// channel numbers come from `snapshot` when given, else from the frame's own blocks in order.
// AnalogSingle (13) needs `snapshot` (left out without it): per device `u32 id, u32 channel_count`
// and one f32 per selected channel.
std::string EncodeDataPacket(const Frame& frame, std::span<const ComponentRequest> components,
                             const AnalogSnapshot* snapshot = nullptr);
std::string EncodeDataPacket(const Frame& frame, std::span<const ComponentType> components);
// The analog blocks of `frame` (or, for AnalogSingle, of `snapshot`) restricted to `channels`
// (1-based across devices as above; empty = all); devices left without channels are dropped.
std::vector<AnalogBlock> SelectAnalogChannels(std::span<const AnalogBlock> blocks,
                                              std::span<const std::uint32_t> channels,
                                              const AnalogSnapshot* numbering);
// Decodes a Data packet's payload (the bytes after the header). `payload_offset` is added to
// reported offsets (pass packet.offset + 8). Unknown component types are skipped by their size.
Frame DecodeDataPayload(std::span<const std::uint8_t> payload, std::uint64_t payload_offset = 0);
inline Frame DecodeDataPacket(const Packet& packet) {
  return DecodeDataPayload(std::span(reinterpret_cast<const std::uint8_t*>(packet.payload.data()), packet.payload.size()),
                           packet.offset + kHeaderBytes);
}

// Discovery (UDP). Request: size 10, type 7, u16 reply port big-endian.
std::string EncodeDiscoverRequest(std::uint16_t reply_port);
// The reply port of a request datagram; throws ProtocolError for anything else.
std::uint16_t DecodeDiscoverRequest(std::span<const std::uint8_t> datagram);
struct DiscoverReply {
  std::string info;            // "host, QTM 2.x (facecap emulator), 5 cameras"
  std::uint16_t base_port = 0; // the server's base port (its little-endian port − 1)
};
// Type-1 packet: info, NUL, u16 base port big-endian; size = 8 + strlen + 1 + 2.
std::string EncodeDiscoverReply(const DiscoverReply& reply);
DiscoverReply DecodeDiscoverReply(std::span<const std::uint8_t> datagram);

inline std::span<const std::uint8_t> AsBytes(std::string_view text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

// Small socket helpers shared by the client and the emulated tracker (POSIX).
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd() { Reset(); }
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.Release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) Reset(other.Release());
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  int Release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  void Reset(int fd = -1);

 private:
  int fd_ = -1;
};

// Writes all bytes, waiting at most `timeout_ms` in total; false on error or timeout (the caller
// closes the connection). Never raises SIGPIPE.
bool SendAll(int fd, std::string_view bytes, int timeout_ms);
// Sets TCP_NODELAY (Nagle off, as the protocol asks) and close-on-exec.
void ConfigureStreamSocket(int fd);

}  // namespace facecap::acq::qtm

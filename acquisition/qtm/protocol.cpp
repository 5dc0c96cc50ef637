#include "acquisition/qtm/protocol.h"

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

namespace facecap::acq::qtm {

std::string Lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}
namespace {

// Little-endian writer/reader. Written with shifts so the codec is right on any host.
class Writer {
 public:
  void U8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void U16(std::uint16_t v) {
    U8(static_cast<std::uint8_t>(v));
    U8(static_cast<std::uint8_t>(v >> 8));
  }
  void U32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void I64(std::int64_t value) {
    const auto v = static_cast<std::uint64_t>(value);
    for (int i = 0; i < 8; ++i) U8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void F32(float v) { U32(std::bit_cast<std::uint32_t>(v)); }
  void PatchU32(std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_[at + static_cast<std::size_t>(i)] = static_cast<char>(v >> (8 * i));
  }
  std::size_t size() const { return out_.size(); }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(std::span<const std::uint8_t> bytes, std::uint64_t base) : bytes_(bytes), base_(base) {}
  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::uint64_t offset() const { return base_ + pos_; }
  void Need(std::uint64_t count, const char* what) const {
    if (count > remaining())
      throw ProtocolError(std::string(what) + " needs " + std::to_string(count) + " bytes but only " +
                              std::to_string(remaining()) + " remain",
                          offset());
  }
  // `count` items of `item_bytes` each. Divides instead of multiplying, so a count that is itself
  // a product of two wire fields (channels × samples) cannot wrap around the check.
  void NeedItems(std::uint64_t count, std::uint64_t item_bytes, const char* what) const {
    if (count > remaining() / item_bytes)
      throw ProtocolError(std::string(what) + " declares " + std::to_string(count) + " items of " +
                              std::to_string(item_bytes) + " bytes but only " + std::to_string(remaining()) +
                              " bytes remain",
                          offset());
  }
  std::uint8_t U8() {
    Need(1, "u8");
    return bytes_[pos_++];
  }
  std::uint16_t U16() {
    Need(2, "u16");
    const std::uint16_t v = static_cast<std::uint16_t>(bytes_[pos_] | bytes_[pos_ + 1] << 8);
    pos_ += 2;
    return v;
  }
  std::uint32_t U32() {
    Need(4, "u32");
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(bytes_[pos_ + static_cast<std::size_t>(i)]) << (8 * i);
    pos_ += 4;
    return v;
  }
  std::int64_t I64() {
    Need(8, "i64");
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(bytes_[pos_ + static_cast<std::size_t>(i)]) << (8 * i);
    pos_ += 8;
    return static_cast<std::int64_t>(v);
  }
  float F32() { return std::bit_cast<float>(U32()); }
  Reader Sub(std::size_t count) {
    Need(count, "component");
    Reader sub(bytes_.subspan(pos_, count), offset());
    pos_ += count;
    return sub;
  }

 private:
  std::span<const std::uint8_t> bytes_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
};

std::uint32_t ReadLe32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

// Starts a component: size placeholder + type; returns where the size goes.
std::size_t BeginComponent(Writer& w, ComponentType type) {
  const std::size_t at = w.size();
  w.U32(0);
  w.U32(static_cast<std::uint32_t>(type));
  return at;
}
void EndComponent(Writer& w, std::size_t at) { w.PatchU32(at, static_cast<std::uint32_t>(w.size() - at)); }

void Encode3d(Writer& w, const Frame& frame, bool with_residuals) {
  const std::size_t markers = frame.positions.size() / 3;
  w.U32(static_cast<std::uint32_t>(markers));
  w.U16(0);  // 2D drop rate
  w.U16(0);  // out-of-sync rate
  for (std::size_t m = 0; m < markers; ++m) {
    w.F32(frame.positions[3 * m]);
    w.F32(frame.positions[3 * m + 1]);
    w.F32(frame.positions[3 * m + 2]);
    if (with_residuals) w.F32(m < frame.residuals.size() ? frame.residuals[m] : -1.0f);
  }
}

void Encode3dNoLabels(Writer& w, const Frame& frame, bool with_residuals) {
  w.U32(static_cast<std::uint32_t>(frame.unlabelled.size()));
  w.U16(0);
  w.U16(0);
  for (const UnlabelledPoint& p : frame.unlabelled) {
    w.F32(p.x);
    w.F32(p.y);
    w.F32(p.z);
    w.U32(p.id);
    if (with_residuals) w.F32(p.residual);
  }
}

void Decode3d(Reader r, Frame& frame, bool with_residuals) {
  const std::uint32_t count = r.U32();
  r.U16();
  r.U16();
  r.NeedItems(count, with_residuals ? 16 : 12, "3D marker list");
  frame.positions.resize(3 * static_cast<std::size_t>(count));
  frame.residuals.assign(count, -1.0f);
  for (std::uint32_t m = 0; m < count; ++m) {
    frame.positions[3 * m] = r.F32();
    frame.positions[3 * m + 1] = r.F32();
    frame.positions[3 * m + 2] = r.F32();
    if (with_residuals) frame.residuals[m] = r.F32();
  }
}

void Decode3dNoLabels(Reader r, Frame& frame, bool with_residuals) {
  const std::uint32_t count = r.U32();
  r.U16();
  r.U16();
  r.NeedItems(count, with_residuals ? 20 : 16, "3DNoLabels marker list");
  frame.unlabelled.resize(count);
  for (UnlabelledPoint& p : frame.unlabelled) {
    p.x = r.F32();
    p.y = r.F32();
    p.z = r.F32();
    p.id = r.U32();
    p.residual = with_residuals ? r.F32() : -1.0f;
  }
}

bool HasAnalogSamples(const Frame& frame) {
  return std::any_of(frame.analog.begin(), frame.analog.end(),
                     [](const AnalogBlock& b) { return b.channel_count > 0 && b.samples_per_channel > 0; });
}

void EncodeAnalog(Writer& w, const Frame& frame) {
  std::uint32_t devices = 0;
  for (const AnalogBlock& b : frame.analog) devices += (b.channel_count > 0 && b.samples_per_channel > 0) ? 1 : 0;
  w.U32(devices);
  for (const AnalogBlock& b : frame.analog) {
    if (b.channel_count == 0 || b.samples_per_channel == 0) continue;  // the SDKs disagree on empty devices
    w.U32(b.device_id);
    w.U32(b.channel_count);
    w.U32(b.samples_per_channel);
    w.U32(b.first_sample);
    // A block that claims more samples than a packet holds is refused before anything is written.
    const std::uint64_t n = static_cast<std::uint64_t>(b.channel_count) * b.samples_per_channel;
    if (n > kMaxPacketBytes / 4)
      throw ProtocolError("analog device " + std::to_string(b.device_id) + " has " + std::to_string(b.channel_count) +
                              " channels × " + std::to_string(b.samples_per_channel) +
                              " samples, more than a packet holds",
                          0);
    for (std::uint64_t i = 0; i < n; ++i) w.F32(i < b.samples.size() ? b.samples[i] : std::nanf(""));
  }
}

void DecodeAnalog(Reader r, Frame& frame) {
  const std::uint32_t devices = r.U32();
  r.NeedItems(devices, 16, "analog device list");  // each device has at least its 16-byte header
  frame.analog.clear();
  frame.analog.reserve(devices);
  for (std::uint32_t d = 0; d < devices; ++d) {
    AnalogBlock block;
    block.device_id = r.U32();
    block.channel_count = r.U32();
    block.samples_per_channel = r.U32();
    block.first_sample = r.U32();
    // Both counts come from the wire: their product fits in 64 bits, 4 × it need not.
    const std::uint64_t n = static_cast<std::uint64_t>(block.channel_count) * block.samples_per_channel;
    r.NeedItems(n, 4, "analog samples (channels × samples per channel)");
    block.samples.resize(static_cast<std::size_t>(n));
    for (float& s : block.samples) s = r.F32();
    frame.analog.push_back(std::move(block));
  }
}

void DecodeTimecode(Reader r, Frame& frame) {
  const std::uint32_t count = r.U32();
  r.NeedItems(count, 12, "timecode list");
  frame.timecodes.resize(count);
  for (Timecode& t : frame.timecodes) {
    t.kind = static_cast<Timecode::Kind>(r.U32());
    t.hi = r.U32();
    t.lo = r.U32();
  }
}

struct ComponentName {
  ComponentType type;
  const char* name;
};
constexpr ComponentName kComponentNames[] = {
    {ComponentType::k3d, "3D"}, {ComponentType::k3dNoLabels, "3DNoLabels"}, {ComponentType::kAnalog, "Analog"},
    {ComponentType::kForce, "Force"}, {ComponentType::k6d, "6D"}, {ComponentType::k6dEuler, "6DEuler"},
    {ComponentType::k2d, "2D"}, {ComponentType::k2dLin, "2DLin"}, {ComponentType::k3dRes, "3DRes"},
    {ComponentType::k3dNoLabelsRes, "3DNoLabelsRes"}, {ComponentType::k6dRes, "6DRes"},
    {ComponentType::k6dEulerRes, "6DEulerRes"}, {ComponentType::kAnalogSingle, "AnalogSingle"},
    {ComponentType::kImage, "Image"}, {ComponentType::kForceSingle, "ForceSingle"},
    {ComponentType::kGazeVector, "GazeVector"}, {ComponentType::kTimecode, "Timecode"},
    {ComponentType::kSkeleton, "Skeleton"}, {ComponentType::kEyeTracker, "EyeTracker"},
};

}  // namespace

ProtocolError::ProtocolError(const std::string& what, std::uint64_t offset)
    : FormatError("QTM RT stream", Position{offset, std::nullopt}, what), offset_(offset) {}

const char* ToString(PacketType type) {
  switch (type) {
    case PacketType::kError: return "Error";
    case PacketType::kCommand: return "Command";
    case PacketType::kXml: return "XML";
    case PacketType::kData: return "Data";
    case PacketType::kNoMoreData: return "NoMoreData";
    case PacketType::kC3dFile: return "C3DFile";
    case PacketType::kEvent: return "Event";
    case PacketType::kDiscover: return "Discover";
    case PacketType::kQtmFile: return "QTMFile";
  }
  return "?";
}

const char* ToString(ComponentType type) {
  for (const ComponentName& c : kComponentNames)
    if (c.type == type) return c.name;
  return "?";
}

bool IsSupported(ComponentType type) {
  switch (type) {
    case ComponentType::k3d:
    case ComponentType::k3dNoLabels:
    case ComponentType::k3dRes:
    case ComponentType::k3dNoLabelsRes:
    case ComponentType::kAnalog:
    case ComponentType::kAnalogSingle:
    case ComponentType::kTimecode: return true;
    default: return false;
  }
}

const char* ToString(EventId id) {
  switch (id) {
    case EventId::kConnected: return "Connected";
    case EventId::kConnectionClosed: return "ConnectionClosed";
    case EventId::kCaptureStarted: return "CaptureStarted";
    case EventId::kCaptureStopped: return "CaptureStopped";
    case EventId::kCalibrationStarted: return "CalibrationStarted";
    case EventId::kCalibrationStopped: return "CalibrationStopped";
    case EventId::kRtFromFileStarted: return "RTfromFileStarted";
    case EventId::kRtFromFileStopped: return "RTfromFileStopped";
    case EventId::kWaitingForTrigger: return "WaitingForTrigger";
    case EventId::kCameraSettingsChanged: return "CameraSettingsChanged";
    case EventId::kQtmShuttingDown: return "QTMShuttingDown";
    case EventId::kCaptureSaved: return "CaptureSaved";
    case EventId::kTrigger: return "Trigger";
  }
  return "Event";
}

std::string_view Packet::Text() const {
  const std::size_t nul = payload.find('\0');
  return std::string_view(payload).substr(0, nul);
}

std::string EncodePacket(PacketType type, std::string_view payload) {
  if (payload.size() > kMaxPacketBytes - kHeaderBytes)
    throw ProtocolError("packet of " + std::to_string(payload.size()) + " bytes exceeds the " +
                            std::to_string(kMaxPacketBytes) + "-byte limit",
                        0);
  Writer w;
  w.U32(static_cast<std::uint32_t>(payload.size() + kHeaderBytes));
  w.U32(static_cast<std::uint32_t>(type));
  w.str().append(payload);
  return std::move(w.str());
}

std::string EncodeString(PacketType type, std::string_view text) {
  std::string payload(text);
  payload.push_back('\0');
  return EncodePacket(type, payload);
}

std::string EncodeEvent(EventId id) {
  return EncodePacket(PacketType::kEvent, std::string(1, static_cast<char>(id)));
}

std::uint8_t DecodeEvent(const Packet& packet) {
  if (packet.type != PacketType::kEvent || packet.payload.size() != 1)
    throw ProtocolError("an Event packet is 9 bytes (header + 1 event byte), got " +
                            std::to_string(packet.payload.size() + kHeaderBytes),
                        packet.offset);
  return static_cast<std::uint8_t>(packet.payload[0]);
}

void PacketReader::Feed(const void* data, std::size_t size) {
  // Compact lazily so a stream of small packets does not move the buffer on every packet.
  if (start_ > 0 && start_ >= buffer_.size() / 2) {
    buffer_.erase(0, start_);
    start_ = 0;
  }
  buffer_.append(static_cast<const char*>(data), size);
}

std::optional<Packet> PacketReader::Next() {
  if (buffered() < kHeaderBytes) return std::nullopt;
  const char* head = buffer_.data() + start_;
  const std::uint32_t size = ReadLe32(head);
  const std::uint32_t type = ReadLe32(head + 4);
  if (size < kHeaderBytes || size > max_bytes_)
    throw ProtocolError("packet declares size " + std::to_string(size) + " (must be 8 .. " +
                            std::to_string(max_bytes_) + ")",
                        consumed_);
  if (type > static_cast<std::uint32_t>(PacketType::kQtmFile))
    throw ProtocolError("unknown packet type " + std::to_string(type), consumed_ + 4);
  if (buffered() < size) return std::nullopt;
  Packet packet;
  packet.type = static_cast<PacketType>(type);
  packet.offset = consumed_;
  packet.payload.assign(head + kHeaderBytes, size - kHeaderBytes);
  start_ += size;
  consumed_ += size;
  return packet;
}

std::string EncodeDataPacket(const Frame& frame, std::span<const ComponentType> components) {
  std::vector<ComponentRequest> requests;
  for (const ComponentType type : components) requests.push_back({type, {}});
  return EncodeDataPacket(frame, requests, nullptr);
}

std::string EncodeDataPacket(const Frame& frame, std::span<const ComponentRequest> components,
                             const AnalogSnapshot* snapshot) {
  Writer w;
  w.U32(0);  // size, patched below
  w.U32(static_cast<std::uint32_t>(PacketType::kData));
  w.I64(frame.timestamp_us);
  w.U32(frame.frame_number);
  const std::size_t count_at = w.size();
  w.U32(0);
  std::uint32_t count = 0;
  for (const ComponentRequest& request : components) {
    const ComponentType type = request.type;
    if (type == ComponentType::kTimecode && frame.timecodes.empty()) continue;
    if (!IsSupported(type)) continue;
    Frame selected;  // the analog blocks this request sends, when not all of the frame's
    const Frame* analog = &frame;
    if (type == ComponentType::kAnalog) {
      if (!request.channels.empty()) {
        selected.analog = SelectAnalogChannels(frame.analog, request.channels, snapshot);
        analog = &selected;
      }
      if (!HasAnalogSamples(*analog)) continue;
    } else if (type == ComponentType::kAnalogSingle) {
      if (!snapshot) continue;
      selected.analog = SelectAnalogChannels(snapshot->latest, request.channels, snapshot);
      analog = &selected;
      if (selected.analog.empty()) continue;
    }
    const std::size_t at = BeginComponent(w, type);
    switch (type) {
      case ComponentType::k3d: Encode3d(w, frame, false); break;
      case ComponentType::k3dRes: Encode3d(w, frame, true); break;
      case ComponentType::k3dNoLabels: Encode3dNoLabels(w, frame, false); break;
      case ComponentType::k3dNoLabelsRes: Encode3dNoLabels(w, frame, true); break;
      case ComponentType::kAnalog: EncodeAnalog(w, *analog); break;
      case ComponentType::kAnalogSingle:
        // Per device: id, channel count, the latest value of each channel (QTM RT component 13).
        w.U32(static_cast<std::uint32_t>(analog->analog.size()));
        for (const AnalogBlock& b : analog->analog) {
          w.U32(b.device_id);
          w.U32(b.channel_count);
          for (std::uint32_t c = 0; c < b.channel_count; ++c)
            w.F32(c < b.samples.size() ? b.samples[c] : std::nanf(""));
        }
        break;
      case ComponentType::kTimecode:
        w.U32(static_cast<std::uint32_t>(frame.timecodes.size()));
        for (const Timecode& t : frame.timecodes) {
          w.U32(static_cast<std::uint32_t>(t.kind));
          w.U32(t.hi);
          w.U32(t.lo);
        }
        break;
      default: break;
    }
    EndComponent(w, at);
    ++count;
  }
  w.PatchU32(count_at, count);
  if (w.size() > kMaxPacketBytes) throw ProtocolError("data packet exceeds the packet size limit", 0);
  w.PatchU32(0, static_cast<std::uint32_t>(w.size()));
  return std::move(w.str());
}

Frame DecodeDataPayload(std::span<const std::uint8_t> payload, std::uint64_t payload_offset) {
  Reader r(payload, payload_offset);
  Frame frame;
  frame.timestamp_us = r.I64();
  frame.frame_number = r.U32();
  const std::uint32_t count = r.U32();
  r.NeedItems(count, 8, "component list");  // every component has at least its header
  for (std::uint32_t c = 0; c < count; ++c) {
    const std::uint64_t at = r.offset();
    const std::uint32_t size = r.U32();
    const std::uint32_t type = r.U32();
    if (size < 8) throw ProtocolError("component declares size " + std::to_string(size) + " (< 8)", at);
    if (size - 8 > r.remaining())
      throw ProtocolError("component of " + std::to_string(size) + " bytes runs past the packet end", at);
    Reader body = r.Sub(size - 8);
    switch (static_cast<ComponentType>(type)) {
      case ComponentType::k3d: Decode3d(body, frame, false); break;
      case ComponentType::k3dRes: Decode3d(body, frame, true); break;
      case ComponentType::k3dNoLabels: Decode3dNoLabels(body, frame, false); break;
      case ComponentType::k3dNoLabelsRes: Decode3dNoLabels(body, frame, true); break;
      case ComponentType::kAnalog: DecodeAnalog(body, frame); break;
      case ComponentType::kTimecode: DecodeTimecode(body, frame); break;
      default: break;  // components facecap does not use are skipped by their size
    }
  }
  return frame;
}

std::string EncodeDiscoverRequest(std::uint16_t reply_port) {
  Writer w;
  w.U32(10);
  w.U32(static_cast<std::uint32_t>(PacketType::kDiscover));
  w.U8(static_cast<std::uint8_t>(reply_port >> 8));  // big-endian, as the SDK's htons()
  w.U8(static_cast<std::uint8_t>(reply_port));
  return std::move(w.str());
}

std::uint16_t DecodeDiscoverRequest(std::span<const std::uint8_t> datagram) {
  Reader r(datagram, 0);
  const std::uint32_t size = r.U32();
  const std::uint32_t type = r.U32();
  if (size != 10 || datagram.size() < 10) throw ProtocolError("discover request must be 10 bytes", 0);
  if (type != static_cast<std::uint32_t>(PacketType::kDiscover)) throw ProtocolError("not a discover packet", 4);
  const std::uint8_t hi = r.U8();
  const std::uint8_t lo = r.U8();
  return static_cast<std::uint16_t>(hi << 8 | lo);
}

std::string EncodeDiscoverReply(const DiscoverReply& reply) {
  Writer w;
  const std::string_view info(reply.info.c_str());  // up to an embedded NUL
  w.U32(static_cast<std::uint32_t>(kHeaderBytes + info.size() + 1 + 2));
  w.U32(static_cast<std::uint32_t>(PacketType::kCommand));
  w.str().append(info);
  w.U8(0);
  w.U8(static_cast<std::uint8_t>(reply.base_port >> 8));
  w.U8(static_cast<std::uint8_t>(reply.base_port));
  return std::move(w.str());
}

DiscoverReply DecodeDiscoverReply(std::span<const std::uint8_t> datagram) {
  Reader r(datagram, 0);
  const std::uint32_t size = r.U32();
  const std::uint32_t type = r.U32();
  if (type != static_cast<std::uint32_t>(PacketType::kCommand)) throw ProtocolError("discover reply must be type 1", 4);
  if (size != datagram.size() || size < kHeaderBytes + 3)
    throw ProtocolError("discover reply size " + std::to_string(size) + " does not match the datagram", 0);
  const auto* text = reinterpret_cast<const char*>(datagram.data()) + kHeaderBytes;
  const std::size_t text_room = size - kHeaderBytes - 2;
  const std::size_t len = strnlen(text, text_room);
  if (len + 1 != text_room) throw ProtocolError("discover reply string is not NUL-terminated before the port", 8 + len);
  DiscoverReply reply;
  reply.info.assign(text, len);
  reply.base_port = static_cast<std::uint16_t>(datagram[size - 2] << 8 | datagram[size - 1]);
  return reply;
}

void UniqueFd::Reset(int fd) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

bool SendAll(int fd, std::string_view bytes, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return false;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLOUT, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) < 0 && errno != EINTR) return false;
  }
  return true;
}

void ConfigureStreamSocket(int fd) {
  int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);
}

}  // namespace facecap::acq::qtm

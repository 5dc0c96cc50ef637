#pragma once
// A hand-written "tracker" for hostile-input tests: it listens on a loopback port and follows a
// script on each connection, speaking as much of the QTM RT framing (FACTS.md §1) as the script
// wants — the greeting, the handshake replies, then whatever bytes the test needs a client to
// meet (lying parameters, misshapen or malformed frames). Header-only, for the client's tests and
// the end-to-end tests that point `facecap record` at it.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "acquisition/qtm/protocol.h"

namespace facecap::test {

namespace qtm = acq::qtm;

class FakeServer {
 public:
  using Script = std::function<void(int fd)>;
  explicit FakeServer(Script script) : script_(std::move(script)) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    ::listen(fd_, 4);
    socklen_t len = sizeof(addr);
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] {
      while (!stop_) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 50) <= 0) continue;
        const int client = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (client < 0) continue;
        ++connections_;
        script_(client);
        ::close(client);
      }
    });
  }
  ~FakeServer() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  FakeServer(const FakeServer&) = delete;
  FakeServer& operator=(const FakeServer&) = delete;
  std::uint16_t port() const { return port_; }
  int connections() const { return connections_; }
  // True once the server is being destroyed: long scripts poll it and return.
  bool stopping() const { return stop_; }

  // Replies to the handshake like QTM (greeting, Version, GetState, GetParameters with `xml`);
  // false when the client went away first.
  static bool Handshake(int fd, const std::string& xml) {
    auto send = [&](const std::string& b) { qtm::SendAll(fd, b, 1000); };
    send(qtm::EncodeCommand("QTM RT Interface connected."));
    qtm::PacketReader reader;
    char buffer[4096];
    for (int replies = 0; replies < 3;) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 2000) <= 0) return false;
      const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
      if (n <= 0) return false;
      reader.Feed(buffer, static_cast<std::size_t>(n));
      while (auto packet = reader.Next()) {
        const std::string text(packet->Text());
        if (text.rfind("Version", 0) == 0) send(qtm::EncodeCommand("Version set to 1.28"));
        else if (text == "GetState") send(qtm::EncodeEvent(qtm::EventId::kConnected));
        else if (text.rfind("GetParameters", 0) == 0) send(qtm::EncodeString(qtm::PacketType::kXml, xml));
        ++replies;
      }
    }
    return true;
  }

  // Parameters as QTM sends them, with the fields hostile tests vary spelled out: the camera
  // frequency, `labels` labels (Labels = that count, one <Label> each) and one analog device
  // (id 1) of `channels` channels at `analog_frequency` (none when channels == 0).
  static std::string ParametersXml(const std::string& frequency, int labels, int channels = 0,
                                   const std::string& analog_frequency = "120") {
    std::string xml = "<QTM_Parameters_Ver_1.28><General><Frequency>" + frequency + "</Frequency></General>";
    xml += "<The_3D><AxisUpwards>+Z</AxisUpwards><Labels>" + std::to_string(labels) + "</Labels>";
    for (int i = 0; i < labels; ++i) xml += "<Label><Name>M" + std::to_string(i + 1) + "</Name><RGBColor>0</RGBColor></Label>";
    xml += "</The_3D>";
    if (channels > 0) {
      xml += "<Analog><Device><Device_ID>1</Device_ID><Device_Name>board</Device_Name><Channels>" +
             std::to_string(channels) + "</Channels><Frequency>" + analog_frequency + "</Frequency>";
      for (int c = 0; c < channels; ++c) xml += "<Channel><Label>ch" + std::to_string(c + 1) + "</Label><Unit>V</Unit></Channel>";
      xml += "</Device></Analog>";
    }
    return xml + "</QTM_Parameters_Ver_1.28>";
  }

 private:
  Script script_;
  int fd_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  std::thread thread_;
};

// Little-endian bytes, for packets qtm::EncodeDataPacket would never write.
inline void PutLe32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>(v >> (8 * i)));
}

// A Data packet holding `frame`'s 3DRes component and one Analog component with a device of
// `channels` channels × `samples` samples per channel whose values are all present (so the
// counts may lie only where a test makes them: samples.size() values are written, whatever the
// counts say).
inline std::string DataPacketWithAnalog(const acq::Frame& frame, std::uint32_t device_id, std::uint32_t channels,
                                        std::uint32_t samples, const std::vector<float>& values) {
  const qtm::ComponentType res[] = {qtm::ComponentType::k3dRes};
  std::string packet = qtm::EncodeDataPacket(frame, res);
  std::string analog;
  PutLe32(analog, 0);  // size, patched below
  PutLe32(analog, static_cast<std::uint32_t>(qtm::ComponentType::kAnalog));
  PutLe32(analog, 1);  // one device
  PutLe32(analog, device_id);
  PutLe32(analog, channels);
  PutLe32(analog, samples);
  PutLe32(analog, 0);  // first sample number
  for (const float v : values) {
    std::uint32_t bits = 0;
    static_assert(sizeof(bits) == sizeof(v));
    std::memcpy(&bits, &v, sizeof(v));
    PutLe32(analog, bits);
  }
  const auto size = static_cast<std::uint32_t>(analog.size());
  for (int i = 0; i < 4; ++i) analog[static_cast<std::size_t>(i)] = static_cast<char>(size >> (8 * i));
  packet += analog;
  // One more component; the packet's size grows by the analog component.
  const auto total = static_cast<std::uint32_t>(packet.size());
  for (int i = 0; i < 4; ++i) packet[static_cast<std::size_t>(i)] = static_cast<char>(total >> (8 * i));
  const std::size_t count_at = 8 + 8 + 4;  // header, timestamp, frame number
  std::uint32_t count = 0;
  for (int i = 0; i < 4; ++i) count |= static_cast<std::uint32_t>(static_cast<unsigned char>(packet[count_at + static_cast<std::size_t>(i)])) << (8 * i);
  ++count;
  for (int i = 0; i < 4; ++i) packet[count_at + static_cast<std::size_t>(i)] = static_cast<char>(count >> (8 * i));
  return packet;
}

}  // namespace facecap::test

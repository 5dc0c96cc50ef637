#pragma once
// A QTM RT client written from FACTS.md §1 and the RT protocol documentation alone: raw POSIX
// sockets and hand-packed little-endian bytes, deliberately not reusing protocol.cpp, so a shared
// misunderstanding between our encoder and decoder cannot hide in the conformance tests.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

namespace facecap::acq::qtm::raw {

inline std::uint32_t U32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}
inline float F32(const std::string& b, std::size_t at) {
  const std::uint32_t u = U32(b, at);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
inline std::uint32_t Bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

struct RawPacket {
  std::uint32_t size = 0, type = 99;
  std::string payload;
  std::string text() const { return std::string(payload.c_str()); }
};

class RawClient {
 public:
  explicit RawClient(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
  }
  ~RawClient() { ::close(fd_); }
  bool connected() const { return connected_; }

  void Send(const std::string& command) { SendPacket(1, command); }
  // A packet of `type` carrying `text` and its NUL (1 Command, 2 XML).
  void SendPacket(std::uint32_t type, const std::string& text) {
    std::string packet(8, '\0');
    const std::uint32_t size = static_cast<std::uint32_t>(8 + text.size() + 1);
    for (int i = 0; i < 4; ++i) {
      packet[i] = static_cast<char>(size >> (8 * i));
      packet[4 + i] = static_cast<char>(type >> (8 * i));
    }
    packet += text;
    packet.push_back('\0');
    ASSERT_EQ(::send(fd_, packet.data(), packet.size(), MSG_NOSIGNAL), static_cast<ssize_t>(packet.size()));
  }
  // How long one read waits for its bytes (tests on a busy machine give more).
  void set_timeout(std::chrono::milliseconds timeout) { timeout_ = timeout; }
  int fd() const { return fd_; }
  // Exactly n bytes or fewer on EOF/timeout (2 s unless set_timeout).
  std::string ReadBytes(std::size_t n) {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + timeout_;
    while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char buffer[65536];
      const ssize_t r = ::recv(fd_, buffer, std::min(sizeof(buffer), n - out.size()), 0);
      if (r <= 0) break;
      out.append(buffer, static_cast<std::size_t>(r));
    }
    return out;
  }
  RawPacket Read(std::string* raw = nullptr) {
    RawPacket p;
    const std::string head = ReadBytes(8);
    if (head.size() < 8) return p;
    p.size = U32(head, 0);
    p.type = U32(head, 4);
    if (p.size >= 8 && p.size < (64u << 20)) p.payload = ReadBytes(p.size - 8);
    if (raw) *raw = head + p.payload;
    return p;
  }
  // Next packet that is not Data (frames may be in flight while commands are answered).
  RawPacket ReadNonData() {
    for (int i = 0; i < 100000; ++i) {
      RawPacket p = Read();
      if (p.type != 3) return p;
    }
    return {};
  }
  RawPacket Command(const std::string& command) {
    Send(command);
    return ReadNonData();
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  std::chrono::milliseconds timeout_{2000};
};


}  // namespace facecap::acq::qtm::raw

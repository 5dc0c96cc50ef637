// QtmClient's UDP data channel (options.udp): the receiving socket and the datagram reader. The
// TCP session, handshake and polling loop are in qtm_client.cpp.
#include <netinet/in.h>
#include <sys/socket.h>

#include <bit>
#include <cerrno>
#include <cstring>

#include "acquisition/qtm/qtm_client.h"
#include "core/error.h"
#include "core/log.h"

namespace facecap::acq::qtm {
namespace {

std::uint32_t ReadU32(const char* p) {
  std::uint32_t value = 0;
  std::memcpy(&value, p, sizeof(value));
  if constexpr (std::endian::native == std::endian::big) value = __builtin_bswap32(value);
  return value;
}

}  // namespace

UniqueFd QtmClient::OpenUdpReceiver(int tcp_fd) {
  // The local address of the TCP connection is the one QTM sees us at and sends to: loopback for
  // a local tracker, the interface facing the tracker otherwise. Nothing else is listened on.
  sockaddr_storage local{};
  socklen_t len = sizeof(local);
  if (::getsockname(tcp_fd, reinterpret_cast<sockaddr*>(&local), &len) != 0)
    throw IoError(std::string("UDP: cannot read the TCP connection's local address: ") + std::strerror(errno));
  if (local.ss_family == AF_INET) reinterpret_cast<sockaddr_in&>(local).sin_port = 0;
  else if (local.ss_family == AF_INET6) reinterpret_cast<sockaddr_in6&>(local).sin6_port = 0;
  else throw IoError("UDP: the TCP connection has an unsupported address family");
  UniqueFd fd(::socket(local.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) throw IoError(std::string("UDP: cannot create a socket: ") + std::strerror(errno));
  // Room for bursts while the I/O thread is descheduled (the kernel caps this at rmem_max).
  const int rcvbuf = 4 << 20;
  ::setsockopt(fd.get(), SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&local), len) != 0)
    throw IoError(std::string("UDP: cannot bind a receive port: ") + std::strerror(errno));
  sockaddr_storage bound{};
  len = sizeof(bound);
  ::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&bound), &len);
  const std::uint16_t port = ntohs(bound.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6&>(bound).sin6_port
                                                               : reinterpret_cast<sockaddr_in&>(bound).sin_port);
  std::lock_guard lock(mutex_);
  stats_.udp_port = port;
  return fd;
}

std::size_t QtmClient::ReceiveDatagrams(int udp_fd, std::vector<char>& buffer, std::size_t max) {
  std::size_t frames = 0;
  for (std::size_t i = 0; i < max; ++i) {
    // MSG_TRUNC: the datagram's real length, even when it did not fit the buffer.
    const ssize_t n = ::recv(udp_fd, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) {
      if (errno == EINTR) continue;
      break;  // EAGAIN: drained; anything else (an ICMP error report) is not ours to act on
    }
    const auto size = static_cast<std::size_t>(n);
    std::uint64_t rejected = 0;
    std::string why;
    if (size > buffer.size()) {
      std::lock_guard lock(mutex_);
      ++stats_.udp_datagrams;
      rejected = ++stats_.udp_oversized;
      why = "oversized datagram (" + std::to_string(size) + " bytes > " + std::to_string(buffer.size()) + ")";
    } else {
      {
        std::lock_guard lock(mutex_);
        ++stats_.udp_datagrams;
      }
      try {
        if (size < kHeaderBytes) throw ProtocolError("datagram of " + std::to_string(size) + " bytes has no packet header", 0);
        const std::uint32_t packet_size = ReadU32(buffer.data());
        const std::uint32_t type = ReadU32(buffer.data() + 4);
        if (packet_size != size)
          throw ProtocolError("packet size " + std::to_string(packet_size) + " != datagram size " + std::to_string(size), 0);
        if (type != static_cast<std::uint32_t>(PacketType::kData))
          throw ProtocolError("packet type " + std::to_string(type) + " is not Data", 4);
        Frame frame = DecodeDataPayload(
            std::span(reinterpret_cast<const std::uint8_t*>(buffer.data()) + kHeaderBytes, size - kHeaderBytes), kHeaderBytes);
        if (HandleFrame(std::move(frame), /*datagram=*/true)) ++frames;
        continue;
      } catch (const Error& e) {
        std::lock_guard lock(mutex_);
        rejected = ++stats_.udp_malformed;
        why = std::string("malformed datagram: ") + e.what();
      }
    }
    // Rate-limited: the 1st, 2nd, 4th, 8th … rejected datagram of each kind is logged.
    if (std::has_single_bit(rejected))
      Log().warn("QTM client {}:{}: dropping a UDP {} ({} so far)", options_.host, options_.port, why, rejected);
  }
  return frames;
}

}  // namespace facecap::acq::qtm

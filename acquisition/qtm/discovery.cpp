#include "acquisition/qtm/discovery.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <span>

#include "core/error.h"

namespace facecap::acq::qtm {

std::vector<DiscoveredTracker> DiscoverTrackers(const DiscoveryOptions& options, const CancelToken* cancel) {
  std::vector<DiscoveredTracker> found;
  const UniqueFd socket_fd(::socket(AF_INET, SOCK_DGRAM, 0));
  const int fd = socket_fd.get();
  if (fd < 0) return found;
  const int yes = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_BROADCAST, &yes, sizeof(yes));
  sockaddr_in local{};
  local.sin_family = AF_INET;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof(local)) != 0) return found;
  socklen_t len = sizeof(local);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &len);
  const std::string request = EncodeDiscoverRequest(ntohs(local.sin_port));
  for (const std::string& address : options.addresses) {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(options.port);
    if (::inet_pton(AF_INET, address.c_str(), &to.sin_addr) != 1) continue;
    // A failed send (no broadcast route in a container) only means nobody answers there.
    ::sendto(fd, request.data(), request.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
  }
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + options.wait;
  std::uint8_t buffer[1024];
  while (Clock::now() < deadline && !(cancel && cancel->cancelled())) {
    pollfd p{fd, POLLIN, 0};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    // At most 50 ms per wait so a cancel is seen promptly.
    if (::poll(&p, 1, static_cast<int>(std::clamp<std::int64_t>(left.count(), 1, 50))) <= 0) continue;
    sockaddr_in from{};
    socklen_t from_len = sizeof(from);
    const ssize_t n = ::recvfrom(fd, buffer, sizeof(buffer), 0, reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n <= 0) continue;
    try {
      const DiscoverReply reply = DecodeDiscoverReply(std::span(buffer, static_cast<std::size_t>(n)));
      char host[INET_ADDRSTRLEN] = {};
      ::inet_ntop(AF_INET, &from.sin_addr, host, sizeof(host));
      DiscoveredTracker tracker{host, static_cast<std::uint16_t>(reply.base_port + 1), reply.info};
      const bool known = std::any_of(found.begin(), found.end(), [&](const DiscoveredTracker& t) {
        return t.host == tracker.host && t.port == tracker.port;
      });
      if (!known) found.push_back(std::move(tracker));
    } catch (const Error&) {
      // Not a discovery reply: ignore, as QTM clients do.
    }
  }
  return found;
}

}  // namespace facecap::acq::qtm

#pragma once
// Internal to the emulated tracker (tracker_server.cpp, tracker_commands.cpp): one connection.
#include <netinet/in.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <vector>

#include "acquisition/qtm/protocol.h"
#include "acquisition/qtm/tracker_server.h"

namespace facecap::acq::qtm {

using Clock = std::chrono::steady_clock;

struct EmulatedTracker::Client {
  UniqueFd fd;
  std::string peer;
  sockaddr_in peer_addr{};
  Clock::time_point connected_at = Clock::now();
  std::mutex send_mutex;            // the clock thread and the client thread both send
  std::atomic<bool> open{true};
  std::atomic<bool> done{false};    // its thread has finished (the acceptor joins it)
  int version_minor = kMaxVersionMinor;
  // Stream request; guarded by the tracker's mutex_.
  bool streaming = false;
  std::vector<ComponentType> components;
  std::string components_key;       // for the per-frame encoding cache
  int divisor = 1;
  bool udp = false;
  sockaddr_in udp_target{};

  bool Send(std::string_view bytes, int timeout_ms) {
    std::lock_guard lock(send_mutex);
    if (!open) return false;
    if (SendAll(fd.get(), bytes, timeout_ms)) return true;
    Close();
    return false;
  }
  // Makes the client thread leave its poll; the fd itself is closed by that thread.
  void Close() {
    open = false;
    ::shutdown(fd.get(), SHUT_RDWR);
  }
};

}  // namespace facecap::acq::qtm

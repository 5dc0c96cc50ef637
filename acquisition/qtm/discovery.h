#pragma once
// QTM UDP discovery (FACTS.md §1): broadcast the 10-byte Discover request to the discovery port
// and collect the trackers that answer (QTM, or the emulated tracker with discovery on) within a
// wait. Shared by `facecap devices` and the studio's recording panel.
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "acquisition/qtm/protocol.h"
#include "core/progress.h"

namespace facecap::acq::qtm {

struct DiscoveredTracker {
  std::string host;        // the address the reply came from
  std::uint16_t port = 0;  // its little-endian command port (the reply's base port + 1)
  std::string info;        // the reply text: "<host name>, QTM 2.x …, N cameras"
  std::string Url() const { return "qtm://" + host + ":" + std::to_string(port); }
};

struct DiscoveryOptions {
  // Where requests go. Tests point this at an emulated tracker's ephemeral discovery port so they
  // never collide with a real QTM (or a `tracker-sim --discovery`) on 22226.
  std::uint16_t port = kDiscoveryPort;
  std::chrono::milliseconds wait{1000};  // how long replies are collected
  // The broadcast address reaches QTM on the LAN; loopback reaches a tracker on this host that
  // listens on 127.0.0.1 only (broadcasts are not delivered there).
  std::vector<std::string> addresses = {"255.255.255.255", "127.0.0.1"};
};

// The trackers that answered, in reply order, without duplicates (same host and port). Never
// throws for network trouble (no socket, no route): the list is then empty. Returns early when
// `cancel` is cancelled.
std::vector<DiscoveredTracker> DiscoverTrackers(const DiscoveryOptions& options = {}, const CancelToken* cancel = nullptr);

}  // namespace facecap::acq::qtm

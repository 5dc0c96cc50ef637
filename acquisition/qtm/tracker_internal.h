#pragma once
// Internal to the emulated tracker (tracker_server.cpp, tracker_client.cpp, tracker_commands.cpp):
// one connection and its send queue, and the command parser.
#include <netinet/in.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "acquisition/qtm/protocol.h"
#include "acquisition/qtm/tracker_server.h"

namespace facecap::acq::qtm {

using Clock = std::chrono::steady_clock;
using SharedPacket = std::shared_ptr<const std::string>;

// One connection. Every packet for it goes through its own bounded queue: whoever sends (the
// clock thread, another client's Broadcast, its own commands) writes what the socket takes now
// without ever waiting, and the client's thread writes the rest as the socket drains. So a client
// that does not read costs only itself: its Data packets are dropped while its queue is full, and
// it is closed when it takes nothing for send_timeout_ms or an event no longer fits.
struct EmulatedTracker::Client {
  enum class Kind {
    kData,   // a frame: dropped (counted) when the queue is full
    kReply,  // a reply or event: the client is closed when it cannot be queued
  };

  // `dropped_total`: a counter over all clients, also bumped for each Data packet dropped (or null).
  Client(UniqueFd socket, std::size_t max_queue_bytes, std::atomic<std::uint64_t>* dropped_total = nullptr);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Queues a packet (writing what the socket takes at once). False when the client is closed or
  // the packet was dropped.
  bool Send(std::string_view bytes) { return Enqueue(std::make_shared<const std::string>(bytes), Kind::kReply); }
  bool Enqueue(SharedPacket packet, Kind kind);
  // The client's thread: writes queued bytes until the socket would block. False on a send error.
  bool Flush();
  // Bytes waiting in the queue, and whether the client's thread may read more commands now.
  std::size_t queued_bytes() const;
  bool accepts_commands() const { return queued_bytes() < max_queue_bytes_; }
  // Queue not empty and nothing written for `timeout` (the client is not reading).
  bool Stalled(Clock::time_point now, std::chrono::milliseconds timeout) const;
  // Makes the client's thread leave its poll; the socket itself is closed by that thread.
  void Close();
  // The client's thread, as it exits: closes the socket.
  void Release();
  void Wake() const;  // interrupts the client thread's poll
  int fd() const { return fd_.get(); }
  int wake_fd() const { return wake_.get(); }
  void DrainWake() const;

  std::string peer;
  sockaddr_in peer_addr{};
  Clock::time_point connected_at = Clock::now();
  std::atomic<bool> open{true};
  std::atomic<bool> done{false};    // its thread has finished (the acceptor joins it)
  std::atomic<std::uint64_t> frames_dropped{0};  // Data packets not queued: the client was behind
  int version_minor = kMaxVersionMinor;  // the client's thread only
  bool handshaken = false;          // the client's thread only: a command packet arrived
  // Stream request; guarded by the tracker's mutex_.
  bool streaming = false;
  std::vector<ComponentRequest> components;
  std::string components_key;       // for the per-frame encoding cache
  int divisor = 1;
  bool udp = false;
  sockaddr_in udp_target{};

 private:
  bool WriteLocked();  // queue_mutex_ held; false on a send error
  void CloseLocked();

  UniqueFd fd_;
  UniqueFd wake_;                   // eventfd
  const std::size_t max_queue_bytes_;
  std::atomic<std::uint64_t>* dropped_total_;
  mutable std::mutex queue_mutex_;  // guards everything below and every write to fd_
  std::deque<SharedPacket> queue_;
  std::size_t front_sent_ = 0;      // bytes of queue_.front() already written
  std::size_t queued_ = 0;          // bytes not yet written
  Clock::time_point last_progress_ = Clock::now();
};

// A client's command, parsed (tracker_commands.cpp). Pure: no socket, no tracker state, so the
// parser can be fuzzed on its own.
struct StreamRequest {
  bool stop = false;
  int divisor = 1;
  bool udp = false;
  std::string udp_host;  // empty: the client's own address
  std::uint16_t udp_port = 0;
  std::vector<ComponentRequest> components;
  std::string key;  // the component list as sent (lower case): equal keys encode equal packets
};

struct TrackerCommand {
  std::vector<std::string> words;  // split on white space
  std::string verb;                // words[0] in lower case; empty for an empty command
  std::string rest;                // the text after the verb
};

TrackerCommand ParseTrackerCommand(std::string_view text);
// The parts of a StreamFrames command after the verb; false for a parse error.
bool ParseStreamFrames(const std::vector<std::string>& words, double rate_hz, StreamRequest& request);

// The analog devices of a take: channel indices grouped by rate, device ids 1, 2, … in that order
// (tracker_takes.cpp).
std::vector<std::vector<int>> AnalogDevices(const core::Take& take);

// A settings packet (`<QTM_Settings>…`, type 2) as far as the emulator understands it
// (tracker_settings.cpp): what it asks to change. Anything else in it makes it unhonourable.
struct SettingsRequest {
  std::optional<double> frequency_hz;               // General/Frequency
  std::vector<std::string> labels;                  // The_3D/Label/Name, in order (empty: none)
  std::vector<std::string> unsupported;             // elements the emulator cannot honour
};
// Throws ProtocolError naming the element for XML that does not parse or has the wrong root.
SettingsRequest ParseSettingsXml(std::string_view xml);

// The reply to `Calibrate` and `GetParameters Calibration`: the emulated cameras' calibration
// in the layout the SDKs read (<calibration> with results and one <camera> per camera).
std::string MakeCalibrationXml(int version_minor, int cameras, bool refine);

// Drives HandleCommand without a socket (the command fuzzer): one client, attached to a tracker
// that was never started, whose replies are collected instead of sent.
class EmulatedTracker::CommandProbe {
 public:
  explicit CommandProbe(EmulatedTracker& tracker);
  ~CommandProbe();
  CommandProbe(const CommandProbe&) = delete;
  CommandProbe& operator=(const CommandProbe&) = delete;
  // Runs one command; returns false when the tracker would close the connection. The replies are
  // those queued since the last call.
  bool Run(std::string_view text);
  std::vector<Packet> TakeReplies();

 private:
  EmulatedTracker& tracker_;
  std::shared_ptr<Client> client_;
  int peer_fd_ = -1;  // the other end of the client's socket pair
};

}  // namespace facecap::acq::qtm

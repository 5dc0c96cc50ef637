#pragma once
// A QTM RT client as a MarkerSource: connects to QTM (or the emulated tracker) on its
// little-endian port, negotiates the protocol version (1.28 down to 1.23), reads the parameters
// (General 3D Analog), requests `StreamFrames AllFrames 3DRes Analog Timecode` (3DNoLabelsRes for
// unlabelled streams) and delivers frames through a bounded queue.
//
// Threading: one I/O thread owns the socket. It never blocks on the consumer: when the queue is
// full the oldest frame is dropped and counted. Network failures, malformed packets (logged) and
// timeouts close the connection: state kDisconnected + SourceEvent kConnectionLost, then
// reconnection with exponential backoff (initial_backoff → max_backoff) and, once streaming again,
// SourceEvent kReconnected. Nothing thrown inside the thread escapes it.
//
// Counters: status().frames_dropped = gaps in the tracker's frame numbers (within a capture,
// including frames missed while reconnecting) + frames dropped from a full queue; stats() has
// them apart.
//
// Hostile or broken trackers: parameters that are malformed or describe a stream facecap cannot
// record (marker_source.h's limits: frequencies, label and channel counts) close the connection
// and set status().refused (retried with backoff: QTM may be reconfigured). A frame whose shape
// differs from what the parameters announced (StreamShape: label count, an analog device's
// channel count, samples per channel) is dropped and counted (stats().shape_mismatches, and as a
// frame-number gap once a good frame follows), and reported as a SourceEvent kOther (the 1st,
// 2nd, 4th … of them). Frame numbering restarts with every capture (CaptureStarted), which is no gap.
// status().latency_ms = how much later than the fastest frame so far this frame arrived, relative
// to the tracker clock (network + queueing jitter; the clocks' offset cancels out).
//
// UDP (options.udp, URL `?udp=1`): the command channel stays on TCP (events, replies, parameters),
// but the Data packets come as datagrams (same layout, one packet per datagram). Per connection
// the client binds an ephemeral UDP port on the local address of its TCP connection (loopback for
// a local tracker, the interface facing QTM otherwise) and requests
// `StreamFrames AllFrames UDP:<port> <components>`; QTM then sends to that port of the address it
// sees the client at. The I/O thread polls both sockets (TCP first, so an event is handled before
// frames that arrived with it). A datagram that is not a well-formed Data packet, or is larger
// than udp_max_datagram_bytes, is counted (stats().udp_malformed / udp_oversized) and dropped;
// the connection stays up. A datagram whose frame number is not above the last one (reordered or
// duplicated) is dropped and counted (udp_late) so frames stay in order; a numbering restart
// without its CaptureStarted event (a jump back of more than kUdpReorderWindow frames) is
// accepted as a new numbering. Lost datagrams show as frame-number gaps, as with TCP.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "acquisition/marker_source.h"
#include "acquisition/qtm/protocol.h"

namespace facecap::acq::qtm {

struct QtmClientOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = kLittleEndianPort;  // QTM's little-endian port (base port + 1)
  bool unlabelled = false;                 // stream 3DNoLabelsRes instead of 3DRes
  bool analog = true;                      // include the Analog component
  bool timecode = true;                    // include the Timecode component
  bool udp = false;                        // receive the Data packets over UDP (see above)
  // UDP: larger datagrams are dropped and counted (udp_oversized). In [24, 65535].
  std::size_t udp_max_datagram_bytes = 65535;
  std::chrono::milliseconds connect_timeout{2000};  // TCP connect + greeting
  std::chrono::milliseconds command_timeout{2000};  // per command reply
  // While a capture runs, no Data packet for this long → state kStalled (back to kStreaming on
  // the next frame). The connection stays open.
  std::chrono::milliseconds stall_timeout{1000};
  std::size_t queue_capacity = 4096;  // frames; full → the oldest is dropped and counted
  bool reconnect = true;
  std::chrono::milliseconds initial_backoff{100};
  std::chrono::milliseconds max_backoff{5000};
  int max_version_minor = kMaxVersionMinor;  // first `Version 1.<max>` is tried, then one lower…
  int min_version_minor = kMinVersionMinor;  // …down to this

  // Throws OptionsError naming the field.
  void Check() const;
  // "qtm://host[:port][?unlabelled=1&analog=0&timecode=0&udp=1]" (a bare key means 1; 0/false
  // switch off). Throws OptionsError naming the URL and what is wrong with it.
  static QtmClientOptions FromUrl(const std::string& url);
};

class QtmClient : public MarkerSource {
 public:
  explicit QtmClient(QtmClientOptions options);  // Check()s the options
  ~QtmClient() override;                         // Stop()
  QtmClient(const QtmClient&) = delete;
  QtmClient& operator=(const QtmClient&) = delete;

  void Start() override;
  void Stop() override;  // state kFinished ("stopped")
  std::optional<Frame> NextFrame(std::chrono::milliseconds timeout) override;
  std::vector<SourceEvent> TakeEvents() override;
  SourceStatus status() const override;
  StreamDescription description() const override;
  // TakeControl, New, Start (each reply checked); false when not connected, a reply is an error
  // or does not arrive within command_timeout. Called from any thread but the I/O thread.
  bool StartCapture() override;
  // TakeControl, Stop.
  bool StopCapture() override;
  // Why the last StartCapture/StopCapture returned false ("'Start' answered 'Measurement is
  // already running'", "no reply within 6500 ms", "not connected to the tracker"); empty after success.
  std::string last_command_error() const override;

  struct Stats {
    std::uint64_t frame_gaps = 0;     // frames missing from the tracker's numbering
    std::uint64_t queue_drops = 0;    // frames dropped because the consumer did not keep up
    std::uint64_t connections = 0;    // successful handshakes
    std::uint64_t protocol_errors = 0;  // connections closed for malformed data
    int version_minor = 0;            // negotiated 1.<minor> of the current/last connection
    // UDP streaming (options.udp):
    std::uint16_t udp_port = 0;       // local UDP port of the current connection, 0 when none
    std::uint64_t udp_datagrams = 0;  // datagrams received (all, good or not)
    std::uint64_t udp_malformed = 0;  // not a well-formed Data packet: dropped
    std::uint64_t udp_oversized = 0;  // larger than udp_max_datagram_bytes: dropped
    std::uint64_t udp_late = 0;       // frame number not above the last (reordered/duplicate): dropped
    // Frames whose shape is not what the parameters announced (StreamShape): dropped.
    std::uint64_t shape_mismatches = 0;
  };
  // A frame number this far (or less) below the last one is a late datagram, not a new numbering.
  static constexpr std::uint32_t kUdpReorderWindow = 256;
  Stats stats() const;

 private:
  struct Command {
    std::vector<std::string> texts;   // sent in order, each reply checked against `expected`
    std::vector<std::string> expected;
    std::promise<bool> done;
  };
  void Run();
  bool Session();  // one connection; returns true if it reached streaming
  void SetState(SourceState state, const std::string& message);
  void PushEvent(SourceEvent::Kind kind, const std::string& text);
  bool RunCommands(std::vector<std::string> texts, std::vector<std::string> expected);
  // Stamps, counts and queues a frame. `datagram`: from UDP, so a late one is dropped (false).
  bool HandleFrame(Frame frame, bool datagram = false);
  // UDP (qtm_client_udp.cpp): a socket bound to an ephemeral port on the TCP connection's local
  // address (throws IoError; the session then ends and reconnects), and draining it without
  // blocking.
  UniqueFd OpenUdpReceiver(int tcp_fd);
  // Reads up to `max` queued datagrams; returns how many Data packets became frames.
  std::size_t ReceiveDatagrams(int udp_fd, std::vector<char>& buffer, std::size_t max);

  QtmClientOptions options_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  int wake_fd_ = -1;  // eventfd: wakes the I/O thread for Stop() and posted commands

  SourceChannel channel_;     // frames (the oldest dropped when full), events, status
  mutable std::mutex mutex_;  // guards everything below
  StreamDescription description_;
  Stats stats_;
  std::deque<std::shared_ptr<Command>> commands_;  // posted, not yet sent
  std::string last_command_error_;
  bool connected_ = false;
  bool capturing_ = true;  // assume a running capture until an event says otherwise
  std::optional<std::uint32_t> last_frame_number_;
  std::int64_t min_offset_ns_ = 0;
  bool have_offset_ = false;
  // Times (ns) of the frames received in the last second, for rate_hz: on the tracker's clock
  // (its timestamps), so a busy receiver that reads a burst late still shows the true rate.
  std::deque<std::int64_t> recent_ns_;
  std::optional<StreamShape> shape_;    // of the current connection's parameters; I/O thread only
};

}  // namespace facecap::acq::qtm

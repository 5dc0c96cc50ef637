#pragma once
// An emulated Qualisys tracker: serves takes over the QTM RT protocol (little-endian port) so the
// acquisition path, the official SDKs and tests can run without hardware.
//
// Behaviour (QTM's, as far as FACTS.md §1 documents it):
// - Greeting `QTM RT Interface connected.`; `Version 1.23`…`1.28` → `Version set to 1.xx`, any
//   other version → Error `Version NOT supported (this emulator serves 1.23 to 1.28)`; `Version`
//   alone → `Version is 1.xx`. Only the little-endian port is served (docs/qtm-emulator.md).
// - Commands (case-insensitive): QTMVersion, ByteOrder, CheckLicense (`License pass`), GetState
//   (Event packet), GetParameters (… Calibration), GetCurrentFrame, StreamFrames
//   AllFrames|Frequency:n|FrequencyDivisor:n [UDP[:addr]:port] <components>, StreamFrames Stop,
//   TakeControl [password], ReleaseControl, New, Start [rtfromfile], Stop, Close, Save, Load,
//   LoadProject, Reprocess, Calibrate [refine], Trig, SetQTMEvent, GetCaptureC3D, GetCaptureQTM,
//   and <QTM_Settings> XML packets. Unknown → Error `Parse Error`. Master-only commands from a
//   regular client → Error `You must be master to issue this command`. docs/qtm-emulator.md
//   lists every reply and every refusal with its reason.
// - Components served: 3D, 3DRes, 3DNoLabels, 3DNoLabelsRes, Analog[:channels],
//   AnalogSingle[:channels], Timecode. Other known components (2D, 6D, Force, Skeleton, …) are
//   accepted and left out of the Data packets; unknown names → Error `Parse Error`. Labelled
//   takes have no unidentified markers, so their 3DNoLabels components are empty; unlabelled
//   takes (metadata "labelling" = "unlabelled") send no labels and every track in 3DNoLabels.
// - Captures: the takes play in order, each a capture: CaptureStarted event (RTfromFileStarted
//   for `Start rtfromfile`), frames at the served rate (the takes' own unless a settings packet
//   set General/Frequency: then the take is sampled at that rate) (steady clock, deadlines from the capture start so jitter never accumulates), then
//   CaptureStopped (RTfromFileStopped), `pause_between_takes_s`, the next take. `New` sends
//   Connected, `Close` ConnectionClosed (after the capture's stop event), and Stop() sends
//   QTMShuttingDown to every client before closing them. Frame numbers are the take's C3D
//   frame numbers (first_frame + row); timestamps are µs from the capture start. Events go to
//   every connected client; Data packets only to clients that asked for a stream.
// - Timecode: SMPTE from take.metadata["timecode"] ("HH:MM:SS:FF", e.g. copied from take.json)
//   at take.metadata["timecode_fps"] (default 30), else derived from the frame time at 30 fps.
// - Analog: each frame carries its share of every channel's samples ([⌊k·R/r⌋, ⌊(k+1)·R/r⌋));
//   channels are grouped into one device per rate (ids 1, 2, …); a device with no samples that
//   frame is left out, and the whole component when none has samples.
// - At most `max_clients`; the next one gets QTM's Error `Connection refused. Max number of
//   clients reached.` and is closed.
//   A connection that sends no command within `handshake_timeout_ms` is closed, so idle sockets
//   cannot hold those places.
// - Hostile or slow clients cost only themselves: each has a bounded send queue (Data packets it
//   cannot take are dropped for it alone; it is closed when it takes nothing for
//   `send_timeout_ms`), and a client behind on its replies is not read until it catches up. The
//   control-command history kept for tests is bounded (the last kControlHistory).
// - UDP streams (`StreamFrames … UDP[:addr]:port`) leave from a socket bound to the server's own
//   address and go only to the requesting client's address, unless `udp_redirect` allows others.
// - Discovery (UDP, optional): a 10-byte request → reply `<host>, QTM 2.x (facecap emulator),
//   N cameras` + the base port (port − 1) big-endian. Clients broadcast it, and a socket bound to
//   127.0.0.1 receives no broadcasts: with a loopback bind the discovery socket listens on every
//   address (broadcasts included) but answers only senders on this machine; with a wider bind
//   it answers every sender.
// Threads: one acceptor, one clock, one per client, one for discovery; every wait is bounded so
// Stop() returns within ~0.2 s, and no thread waits for another client's socket. Nothing throws
// out of those threads (errors are logged).
#include <netinet/in.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <list>
#include <optional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "acquisition/marker_source.h"
#include "acquisition/qtm/protocol.h"
#include "core/take.h"

namespace facecap::acq::qtm {

// Faults injected into the served stream, all drawn from one seeded generator.
struct TrackerFaults {
  double drop = 0.0;                // probability a frame is not sent (frame numbers still advance)
  double disconnect_after_s = 0.0;  // > 0: close each client connection after this long
  double jitter_ms = 0.0;           // each frame is sent up to this much late (uniform)
  double corrupt = 0.0;             // probability a Data packet has 1–4 random bytes overwritten
  std::uint64_t seed = 1;
  // "drop:0.05,disconnect-after:2,jitter-ms:3,corrupt:0.01,seed:7" (any subset, any order; "" = none).
  // Throws OptionsError naming the bad item.
  static TrackerFaults Parse(const std::string& spec);
  void Check() const;
};

struct EmulatedTrackerOptions {
  std::string bind_address = "127.0.0.1";  // "0.0.0.0" to serve other hosts (only when asked)
  std::uint16_t port = kLittleEndianPort;  // little-endian command port; 0 = ephemeral
  bool discovery = false;                  // answer UDP discovery
  std::uint16_t discovery_port = 22226;    // 0 = ephemeral
  int max_clients = 10;
  bool autostart = true;            // start the first capture on Start(); false = wait for `Start`
  bool loop = false;                // after the last take, start over with the first
  double pause_between_takes_s = 0.5;
  int cameras = 5;
  std::string host_name = "facecap";  // in discovery replies
  // TakeControl: when not empty, `TakeControl <password>` must give it (else QTM's `Wrong or
  // missing password`); empty = any password (or none) is accepted.
  std::string password;
  int send_timeout_ms = 2000;         // a client that takes no byte this long (queue not empty) is dropped
  // A connection that has sent no command packet this long after connecting is closed (> 0).
  int handshake_timeout_ms = 5000;
  // Bytes queued for one client beyond which its Data packets are dropped and its commands not
  // read (>= 64 KiB); events beyond twice this close it.
  std::size_t max_send_queue_bytes = 1u << 20;
  // Let `StreamFrames … UDP:addr:port` name another host than the client's own (QTM does; off
  // by default, so a client cannot aim the stream at a third party).
  bool udp_redirect = false;
  TrackerFaults faults;
  // How long after a capture starts (its CaptureStarted event) its frame 0 is sent, like QTM's
  // start delay: hardware that runs with the capture is told this far ahead, so that a sound card
  // with a deep buffer still sounds the sync signal in step with the frames (0..10 s).
  double capture_start_delay_s = 0.0;
  // Called on the clock thread as each capture starts, with the index of the take (into the takes
  // given to the tracker) and when its frame 0 will be sent. Must not block.
  std::function<void(std::size_t take, std::chrono::steady_clock::time_point frame0)> on_capture_started;
  // Throws OptionsError naming the field.
  void Check() const;
};

// One served frame: what every component of a Data packet is encoded from.
struct ServedFrame {
  Frame frame;
  AnalogSnapshot analog_latest;  // every device's latest sample per channel (AnalogSingle)
};

class EmulatedTracker {
 public:
  // All takes must share the rate and, when labelled, the marker names (one stream description;
  // unlabelled takes may differ in track count); throws Error otherwise,
  // OptionsError for bad options, Error for no takes or a take with rate <= 0.
  EmulatedTracker(std::vector<core::Take> takes, EmulatedTrackerOptions options = {});
  ~EmulatedTracker();  // Stop()
  EmulatedTracker(const EmulatedTracker&) = delete;
  EmulatedTracker& operator=(const EmulatedTracker&) = delete;

  // Binds and starts serving. Throws IoError when the port cannot be bound (names address:port).
  void Start();
  // Closes every connection and joins every thread; idempotent.
  void Stop();

  std::uint16_t port() const { return port_; }                      // bound TCP port (after Start)
  std::uint16_t discovery_port() const { return discovery_port_; }  // bound UDP port, 0 if off
  StreamDescription description() const;  // as served now (a settings packet may change rate and labels)
  bool capturing() const;
  int client_count() const;
  std::uint64_t frames_served() const { return frames_served_.load(); }  // clock ticks sent or dropped
  std::uint64_t frames_dropped() const { return frames_dropped_.load(); }  // by the drop fault
  // Data packets not queued for a client because it was behind (its queue full), over all clients.
  std::uint64_t frames_dropped_behind() const { return frames_dropped_behind_.load(); }
  // Blocks until the last take's capture has stopped (not with loop), at most `timeout`.
  bool WaitUntilFinished(std::chrono::milliseconds timeout) const;
  // What `Start`/`Stop` from a master client do (for the CLI and tests): start the next take's
  // capture now (false if one is running), stop the running one (false if none).
  bool StartCapture();
  bool StopCapture();
  // The capture-control commands clients sent (TakeControl, ReleaseControl, New, Start, Stop,
  // Close, Save; lower case, in arrival order, refused ones included), so tests and tools can see
  // what a master client did. Only the last kControlHistory are kept; control_command_count()
  // counts them all.
  static constexpr std::size_t kControlHistory = 256;
  std::vector<std::string> ControlCommands() const;
  std::uint64_t control_command_count() const;

  // The takes of a session folder (takes/<id>/markers.c3d, or markers_unlabelled.c3d), in take-id
  // order, only those of `emotion` when it is not empty, each with metadata "take_id" and, from
  // take.json, "timecode"/"timecode_fps"/"capture_start_s". Throws FormatError for a take.json
  // that does not load, Error when nothing is left to serve.
  static std::vector<core::Take> LoadSessionTakes(const std::filesystem::path& session_dir, bool unlabelled = false,
                                                  const std::string& emotion = {});

  struct Client;        // one connection (tracker_internal.h)
  class CommandProbe;   // runs commands without a socket, for the fuzzer (tracker_internal.h)

 private:
  void AcceptLoop();
  void ClockLoop();
  void DiscoveryLoop();
  void ClientLoop(std::shared_ptr<Client> client);
  // Handles one command packet's text; returns false when the connection is to be closed.
  bool HandleCommand(Client& client, std::string_view text);
  // Handles one <QTM_Settings> packet (tracker_commands.cpp); false when the connection is to be closed.
  bool HandleSettings(Client& client, std::string_view xml);
  void Broadcast(const std::string& bytes);
  // Frame `index` of a capture of `take` served at `rate_hz` (tracker_takes.cpp).
  ServedFrame MakeFrame(const core::Take& take, std::int64_t index, double rate_hz) const;
  // How many frames a capture of `take` has at `rate_hz`.
  static std::int64_t ServedFrameCount(const core::Take& take, double rate_hz);

  std::vector<core::Take> takes_;
  EmulatedTrackerOptions options_;
  StreamDescription description_;  // guarded by mutex_ (settings packets change it)
  std::uint16_t port_ = 0, discovery_port_ = 0;
  int listen_fd_ = -1, udp_fd_ = -1;  // udp_fd_: discovery
  int data_fd_ = -1;                   // UDP streams, bound to the server's address

  mutable std::mutex mutex_;  // guards everything below
  mutable std::condition_variable cv_;
  std::vector<std::shared_ptr<Client>> clients_;  // open connections
  std::list<std::pair<std::thread, std::shared_ptr<Client>>> client_threads_;  // reaped when done
  std::shared_ptr<Client> master_;
  bool running_ = false;
  bool capturing_ = false;
  bool start_requested_ = false, stop_requested_ = false;
  bool any_capture_ = false, finished_ = false;
  bool auto_pending_ = false;  // autostart: the next take starts at auto_start_at_
  bool from_file_requested_ = false;  // the requested capture is `Start rtfromfile`
  bool capture_from_file_ = false;    // the running (or last) capture is RT from file
  bool close_after_stop_ = false;     // `Close`: ConnectionClosed follows the capture's stop event
  EventId state_ = EventId::kConnected;  // what GetState reports
  std::chrono::steady_clock::time_point auto_start_at_;
  std::size_t current_take_ = 0;   // the take being (or last) captured
  std::size_t next_take_ = 0;
  std::optional<ServedFrame> last_frame_;
  std::deque<std::string> control_commands_;  // the last kControlHistory
  std::uint64_t control_command_count_ = 0;

  std::atomic<std::uint64_t> frames_served_{0}, frames_dropped_{0}, frames_dropped_behind_{0};
  std::thread accept_thread_, clock_thread_, discovery_thread_;
};

// Whether a tracker bound to `bind_address` answers a discovery request from `from`: always
// with a wider bind than loopback; with a loopback bind only senders on this machine (loopback,
// or one of the machine's own addresses). Throws OptionsError for a malformed bind address.
bool DiscoveryAnswers(const std::string& bind_address, const sockaddr_in& from);

}  // namespace facecap::acq::qtm

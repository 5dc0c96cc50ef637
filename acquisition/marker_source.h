#pragma once
// One interface for every live or replayed marker stream (QTM RT, USB, replay files). A source
// runs its own I/O thread; consumers pull frames from a bounded queue and watch a status channel.
// Exceptions never cross from that thread: failures become status updates (state + message).
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/frame.h"

namespace facecap::acq {

enum class SourceState { kConnecting, kStreaming, kStalled, kDisconnected, kFinished };
const char* ToString(SourceState state);

struct SourceStatus {
  SourceState state = SourceState::kConnecting;
  std::string message;              // why the state changed (error text, "end of file", …)
  double rate_hz = 0.0;             // measured frame rate over the last second
  std::uint64_t frames_received = 0;
  std::uint64_t frames_dropped = 0; // gaps in the tracker's frame numbers
  double latency_ms = 0.0;          // receive → queue (or tracker clock → host clock when known)
  std::uint64_t status_sequence = 0;  // increments on every change
};

// What a source knows about its stream before the first frame (from QTM's GetParameters, the
// file header, or the USB device descriptor).
struct StreamDescription {
  double rate_hz = 0.0;
  std::vector<std::string> marker_names;  // empty for an unlabelled stream
  bool unlabelled = false;
  struct AnalogChannelInfo {
    std::string name;
    std::string unit;
    double rate_hz = 0.0;
    std::uint32_t device_id = 0;
  };
  std::vector<AnalogChannelInfo> analog;
};

// Events the tracker reports besides frames (QTM RT event packets).
struct SourceEvent {
  enum class Kind { kCaptureStarted, kCaptureStopped, kConnectionLost, kReconnected, kOther } kind = Kind::kOther;
  std::string text;
  std::int64_t received_ns = 0;
};

class MarkerSource {
 public:
  virtual ~MarkerSource() = default;
  // Starts the I/O thread (connecting, negotiating, requesting the stream). Never throws for
  // network problems: those appear in status(). Throws OptionsError for a bad URL/options.
  virtual void Start() = 0;
  // Stops the thread and closes the connection; idempotent.
  virtual void Stop() = 0;
  // The next frame, waiting up to `timeout`; nullopt on timeout or when the stream has ended.
  virtual std::optional<Frame> NextFrame(std::chrono::milliseconds timeout) = 0;
  // Pending events (drained).
  virtual std::vector<SourceEvent> TakeEvents() = 0;
  virtual SourceStatus status() const = 0;
  // Valid once status().state has reached kStreaming at least once.
  virtual StreamDescription description() const = 0;
  // Ask the tracker to start/stop a capture (QTM master mode). Returns false when not supported.
  virtual bool StartCapture() { return false; }
  virtual bool StopCapture() { return false; }
  // Why the last StartCapture/StopCapture returned false, in the tracker's words when it gave
  // some; a generic reason for sources that take no capture commands.
  virtual std::string last_command_error() const { return "the source does not take capture commands"; }
};

// Opens "qtm://host[:port]", "replay://FILE[?speed=X]" or "usb://VID:PID". Throws OptionsError
// naming the URL and the schemes it knows.
std::unique_ptr<MarkerSource> OpenSource(const std::string& url);

}  // namespace facecap::acq

#pragma once
// One interface for every live or replayed marker stream (QTM RT, USB, replay files). A source
// runs its own I/O thread; consumers pull frames from a bounded queue and watch a status channel.
// Exceptions never cross from that thread: failures become status updates (state + message).
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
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
  // The last failure (malformed data, a lost connection), kept after the state moves on, so a
  // recorder that got nothing can say why; empty when there was none.
  std::string last_error;
  // Non-empty while the source refuses what the tracker offers because it cannot be recorded
  // (its parameters break DescriptionProblem's rules): why. The source keeps retrying (the
  // tracker may be reconfigured), but a recorder waiting for a stream can give up at once.
  std::string refused;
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

// What facecap records from any source: a stream description beyond these (from QTM's
// parameters, a file's header, a USB device's description or a take journal's header) cannot be
// stored (C3D's 16-bit counts) or would make one take need memory out of all proportion to what
// was received, so sources and the recorder refuse it at start, naming the field.
inline constexpr double kMinStreamRateHz = 0.1;
inline constexpr double kMaxStreamRateHz = 100000.0;        // beyond the fastest high-speed camera modes
inline constexpr std::size_t kMaxStreamMarkers = 65535;     // C3D POINT:USED is a 16-bit count
inline constexpr std::size_t kMaxAnalogChannels = 4096;     // all devices together
inline constexpr double kMaxAnalogRateHz = 1'000'000.0;     // per channel
inline constexpr double kMaxAnalogSamplesPerFrame = 65535;  // C3D: analog samples per frame is a 16-bit word

// Why `description` cannot be recorded, naming the field and the rule ("rate_hz = 1e+300 must be
// in [0.1, 100000] Hz", "analog[2].rate_hz = 1e+12 …"); empty when it can.
std::string DescriptionProblem(const StreamDescription& description);

// The frame shape a description announces, for checking frames as they arrive: a labelled stream
// sends 3 coordinates per label (and one residual per label, or none); every analog block comes
// from an announced device with exactly the channels announced for it, carries channels ×
// samples values, and at most 8 × (analog rate / frame rate) + 64 samples per channel (QTM may
// deliver a few frames' analog at once, never thousands).
class StreamShape {
 public:
  explicit StreamShape(const StreamDescription& description);
  // Why `frame` does not fit (empty when it does), e.g. "analog device 1 sent 4294967295
  // channels, the stream announced 2".
  std::string Problem(const Frame& frame) const;
  std::string BlockProblem(const AnalogBlock& block) const;

 private:
  struct Device {
    std::uint32_t channels = 0;
    std::uint64_t max_samples = 0;  // per channel and block
  };
  std::size_t markers_ = 0;
  std::vector<std::pair<std::uint32_t, Device>> devices_;  // by device id, sorted
};

// Events the tracker reports besides frames (QTM RT event packets).
struct SourceEvent {
  enum class Kind { kCaptureStarted, kCaptureStopped, kConnectionLost, kReconnected, kOther } kind = Kind::kOther;
  std::string text;
  std::int64_t received_ns = 0;
};

// What every source shares with its consumers, so an adapter is its protocol and nothing else:
// the bounded frame queue, the pending events and the status block, under one lock of their own.
// The source's I/O thread produces; any thread consumes. Close() (the source's Stop) wakes every
// wait at once: NextFrame then returns what is still queued and nullopt without waiting, and the
// producer's Push (when it waits for room) and SleepUntil return false.
class SourceChannel {
 public:
  enum class WhenFull {
    kDropOldest,  // live sources: the oldest frame goes, counted in queue_drops and frames_dropped
    kWait,        // replays: Push waits for room (back-pressure instead of loss)
  };
  SourceChannel(std::size_t capacity, WhenFull when_full);

  // Producer side. Queues a frame, running `update` on the status under the same lock first (the
  // frame's counters, the state), so a consumer never sees the frame without them. False when the
  // channel is closed (nothing is queued, `update` does not run).
  template <typename Update>
  bool Push(Frame frame, Update&& update) {
    std::unique_lock lock(mutex_);
    if (!WaitForRoom(lock)) return false;
    update(status_);
    QueueLocked(std::move(frame));
    lock.unlock();
    frame_ready_.notify_one();
    return true;
  }
  bool Push(Frame frame) {
    return Push(std::move(frame), [](SourceStatus&) {});
  }
  void PushEvent(SourceEvent::Kind kind, std::string text, std::int64_t received_ns);
  // State + message; status_sequence counts the changes (setting the same pair again is none).
  // kFinished also ends NextFrame's waiting once the queue is empty.
  void SetState(SourceState state, const std::string& message);
  // Any other change to the status, under the lock (`edit` must not call back into the channel).
  template <typename Edit>
  void UpdateStatus(Edit&& edit) {
    {
      std::lock_guard lock(mutex_);
      edit(status_);
    }
    frame_ready_.notify_all();  // a state change may end a consumer's wait
  }
  // Waits until `deadline` or Close(), whichever is first; false when closed.
  bool SleepUntil(std::chrono::steady_clock::time_point deadline);
  void Close();  // see above; idempotent
  void Open();   // before the source starts (again)
  bool closed() const;

  // Consumer side (MarkerSource's NextFrame/TakeEvents/status).
  std::optional<Frame> NextFrame(std::chrono::milliseconds timeout);
  std::vector<SourceEvent> TakeEvents();
  SourceStatus status() const;
  SourceState state() const;          // status().state without copying the rest
  std::uint64_t queue_drops() const;  // frames dropped because the consumer did not keep up
  std::size_t queued() const;

 private:
  bool WaitForRoom(std::unique_lock<std::mutex>& lock);  // false when closed
  void QueueLocked(Frame frame);

  const std::size_t capacity_;
  const WhenFull when_full_;
  mutable std::mutex mutex_;
  std::condition_variable frame_ready_, space_ready_, wake_;  // wake_: SleepUntil, ended by Close
  std::deque<Frame> queue_;
  std::vector<SourceEvent> events_;
  SourceStatus status_;
  std::uint64_t queue_drops_ = 0;
  bool closed_ = false;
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
// Parses `url` as OpenSource would, without opening anything, touching the disk or the network:
// throws the same OptionsError for a URL OpenSource would refuse.
void CheckSourceUrl(const std::string& url);

}  // namespace facecap::acq

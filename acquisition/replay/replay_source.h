#pragma once
// MarkerSource for "replay://FILE[?speed=X][&loop=1]": plays any marker file facecap reads
// (io::ReadTake: C3D, QTM TSV, TRC, …) as if a tracker were streaming it.
//
// Contract:
// - Start() reads the file on the caller's thread. A file that cannot be read or parsed throws
//   its IoError/FormatError from Start() (status() then holds kDisconnected and the same message),
//   so a CLI fails fast with the reader's precise message. Nothing else throws.
// - Frames: frame_number = take.first_frame + row (rows keep counting across loops),
//   timestamp_us = row / rate (the take's clock, also counting across loops), positions in the
//   take's marker order (NaN = missing), residuals from the take (−1 missing), received_ns the
//   host monotonic time of emission. Analog: one AnalogBlock per distinct channel rate
//   (device_id = index of that rate group, in order of first appearance), holding the samples that
//   fall into the frame's interval; StreamDescription::analog lists channels in take order with
//   that device_id.
// - Pacing: row i is due at start + i / (rate × speed) on the steady clock, an absolute schedule
//   so sleep jitter never accumulates. speed = 0 emits as fast as the consumer takes frames.
//   The queue is bounded; the player waits (it never drops) when the consumer falls behind.
// - Take events (Event::name) are reported as SourceEvent kOther when playback reaches them.
// - After the last row (and no loop) the state becomes kFinished; queued frames stay readable.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "acquisition/marker_source.h"
#include "core/take.h"

namespace facecap::acq {

struct ReplaySourceOptions {
  std::filesystem::path file;
  double speed = 1.0;               // × real time; 0 = as fast as possible
  bool loop = false;                // start over at the end (never kFinished)
  std::size_t queue_capacity = 256; // frames buffered ahead of the consumer
  // Throws OptionsError naming the field and rule.
  void Check() const;
};

// Parses "replay://FILE[?speed=X][&loop=0|1]". FILE is taken verbatim (absolute or relative to
// the working directory). Throws OptionsError naming the URL and the bad part.
ReplaySourceOptions ParseReplayUrl(const std::string& url);

class ReplaySource : public MarkerSource {
 public:
  // Checks options (throws OptionsError); does not open the file yet.
  explicit ReplaySource(ReplaySourceOptions options);
  // Plays an in-memory take (for tests and the simulator); `options.file` is only a label.
  ReplaySource(core::Take take, ReplaySourceOptions options);
  ~ReplaySource() override;  // Stop()
  ReplaySource(const ReplaySource&) = delete;
  ReplaySource& operator=(const ReplaySource&) = delete;

  void Start() override;  // see the contract above for what throws
  void Stop() override;
  std::optional<Frame> NextFrame(std::chrono::milliseconds timeout) override;
  std::vector<SourceEvent> TakeEvents() override;
  SourceStatus status() const override;
  StreamDescription description() const override;

 private:
  void PrepareTake();
  void Run();
  Frame MakeFrame(std::int64_t index) const;
  void SetState(SourceState state, const std::string& message);

  ReplaySourceOptions options_;
  core::Take take_;
  bool have_take_ = false;
  StreamDescription description_;
  struct AnalogGroup {
    double rate_hz = 0.0;
    std::vector<int> channels;  // indices into take_.analog
  };
  std::vector<AnalogGroup> analog_groups_;

  std::thread thread_;
  SourceChannel channel_;       // frames (back-pressure, never dropped), events, status
  mutable std::mutex mutex_;    // guards description_ and emitted_ns_
  std::deque<std::int64_t> emitted_ns_;  // for the measured rate over the last second
};

}  // namespace facecap::acq

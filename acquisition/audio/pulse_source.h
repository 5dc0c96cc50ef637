#pragma once
// AudioSource over a PulseAudio record stream ("pulse://SOURCE"; OpenAudioSource makes one).
//
// Contract beyond audio_source.h:
// - The I/O thread owns a libpulse event loop; it connects (bounded by connect_timeout_ms),
//   opens a float32 record stream at the requested rate and channels (PulseAudio converts), with
//   fragments of fragment_ms, and never follows the stream to another device (DONT_MOVE): a
//   source that goes away is a disconnection, retried with backoff (250 ms doubling up to
//   reconnect_max_ms), not a silent switch.
// - Blocks are exactly fragment_ms long (rate × fragment_ms / 1000 frames), except the last one
//   flushed by Stop() and one cut short by a hole PulseAudio reports in the stream.
// - host_ns comes from a clock model host(sample) = base + sample / rate. Every read callback
//   gives one measurement of base: the newest sample delivered cannot have been captured after
//   the callback ran, so base ≤ now − (samples delivered so far) / rate, with near-equality when
//   nothing delayed the data. The model keeps the earliest measurement of the last two
//   seconds (scheduling delays only ever make a measurement later), follows a device clock that
//   drifts against CLOCK_MONOTONIC within that window, and re-anchors when every measurement for
//   250 ms is more than 50 ms later than the model (the source paused or the server dropped data),
//   or at once when PulseAudio reports that a suspended source resumed. A suspension is kStalled;
//   it loses no samples (none were captured), so first_sample stays contiguous and host_ns jumps.
//   PulseAudio's own latency report is not used: on monitor sources its interpolation was off by
//   the sink's start-up latency (≈ 700 ms) and drifted by 10 ms per fragment between its ≈ 1 s
//   timing updates (measured with PulseAudio 16.1).
// - On a sink's monitor the data arrives when the sink renders it, so host_ns is the render time:
//   up to one of the sink's fragments before the sample is "played".
// - After a reconnection the counter first_sample skips the samples that the gap would have held
//   (from the clock model), and they count as lost.
// - Overruns inside the server (the I/O thread starved for longer than the server's 2-second
//   record buffer) are not reported by PulseAudio for record streams and go uncounted; everything
//   the client sees (queue drops, holes) is counted.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include "acquisition/audio/audio_source.h"

struct pa_stream;

namespace facecap::acq {

namespace pulse {
class Loop;
class Context;
}  // namespace pulse

class PulseAudioSource : public AudioSource {
 public:
  // `source` "" = the server's default source. Checks options (throws OptionsError).
  PulseAudioSource(std::string source, AudioSourceOptions options);
  ~PulseAudioSource() override;  // Stop()
  PulseAudioSource(const PulseAudioSource&) = delete;
  PulseAudioSource& operator=(const PulseAudioSource&) = delete;

  void Start() override;
  void Stop() override;
  std::optional<AudioBlock> NextBlock(std::chrono::milliseconds timeout) override;
  AudioStatus status() const override;
  AudioFormat format() const override { return format_; }

 private:
  void Run();
  bool OpenStream(pulse::Context& context, std::string* error);
  void StreamUntilFailure(pulse::Context& context, std::string* error);
  void CloseStream();
  static void OnRead(pa_stream* stream, std::size_t bytes, void* self);
  static void OnSuspended(pa_stream* stream, void* self);
  void ReadAvailable();
  void UpdateClock(std::int64_t now_ns, std::int64_t readable_frames);
  std::int64_t HostNs(std::uint64_t sample) const;
  void AppendFrames(const float* samples, std::int64_t frames);
  void Emit(AudioBlock block);
  void FlushPending();
  void SetState(AudioState state, const std::string& message);
  bool Stopping() const { return stop_.load(); }
  std::string SourceLabel() const;
  std::string StreamingMessage() const;

  std::string source_;
  AudioSourceOptions options_;
  AudioFormat format_;
  std::int64_t block_frames_;
  std::size_t queue_capacity_;

  std::unique_ptr<pulse::Loop> loop_;  // run by the I/O thread only; Stop() may Wakeup() it
  std::thread thread_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::condition_variable block_ready_, stop_requested_;
  std::deque<AudioBlock> queue_;
  AudioStatus status_;

  // I/O-thread state.
  pa_stream* stream_ = nullptr;
  std::uint64_t next_sample_ = 0;  // counter of the next sample PulseAudio delivers
  AudioBlock pending_;             // peeked samples not yet a whole block
  std::deque<std::pair<std::int64_t, double>> clock_window_;  // (when, base ns), increasing
  double base_ns_ = 0.0;           // host time of sample 0 by the clock model
  std::int64_t late_since_ns_ = -1;  // start of a run of measurements far later than the model
  double late_min_ns_ = 0.0;
  bool have_clock_ = false;
  bool gap_pending_ = false;       // a reconnection happened; skip the gap at the next data
  bool suspended_ = false;         // PulseAudio reported the source suspended
  std::int64_t last_data_ns_ = 0;
};

}  // namespace facecap::acq

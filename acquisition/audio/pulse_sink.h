#pragma once
// AudioSink over a PulseAudio playback stream ("pulse://SINK"; OpenAudioSink makes one).
//
// Contract beyond audio_source.h:
// - The constructor connects and creates a float32 stream at the format's rate and channels, with
//   a total latency (server buffer + device) of about buffer_ms, refilled every fragment_ms; it
//   throws IoError naming the server and the sink (and the sinks there are) when that fails or
//   takes longer than open_timeout_ms. The stream never follows its sink elsewhere (DONT_MOVE).
// - There is no thread: Write/Drain run the client's event loop, so the sink belongs to one
//   thread. status() may be read from any thread.
// - After an underrun PulseAudio waits for the buffer to refill before playing on (its default
//   prebuffering), so the audio stays complete but later samples play later; underruns counts
//   them and next_sample_host_ns follows the shift.
// - Destroying the sink without Drain() drops what is still buffered.
// - Recording this sink's monitor: a sink that mixes a starting stream in by rewinding
//   (PulseAudio's default) hands the monitor the stream minus its first milliseconds;
//   PrivatePulseServer's sink does not rewind, so there every sample arrives.
#include <memory>
#include <mutex>
#include <string>

#include "acquisition/audio/audio_source.h"

struct pa_stream;

namespace facecap::acq {

namespace pulse {
class Loop;
class Context;
}  // namespace pulse

class PulseAudioSink : public AudioSink {
 public:
  // `sink` "" = the server's default sink; `url` only labels messages.
  PulseAudioSink(std::string url, std::string sink, AudioFormat format, AudioSinkOptions options);
  ~PulseAudioSink() override;
  PulseAudioSink(const PulseAudioSink&) = delete;
  PulseAudioSink& operator=(const PulseAudioSink&) = delete;

  AudioFormat format() const override { return format_; }
  void Write(std::span<const float> interleaved) override;
  void Drain() override;
  AudioSinkStatus status() const override;

 private:
  void Open();
  void ThrowIfBroken(const char* doing);
  [[noreturn]] void Fail(const char* doing);
  void UpdateTiming();
  std::string SinkLabel() const;
  static void OnUnderflow(pa_stream* stream, void* self);

  std::string url_;
  std::string sink_;
  AudioFormat format_;
  AudioSinkOptions options_;
  std::unique_ptr<pulse::Loop> loop_;
  std::unique_ptr<pulse::Context> context_;
  pa_stream* stream_ = nullptr;
  mutable std::mutex mutex_;  // guards status_
  AudioSinkStatus status_;
};

}  // namespace facecap::acq

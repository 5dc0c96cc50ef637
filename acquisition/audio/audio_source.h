#pragma once
// Live audio in and out of the acquisition library: the AudioSource seam (like MarkerSource: its
// own I/O thread, a bounded block queue, a status channel; nothing throws across the thread) and
// AudioSink, the playback side used from one writing thread. The backend is PulseAudio
// (`pulse://NAME`); acquisition/audio/pulse_server.h starts a private server for tests and demos.
//
// Clocks: every host time is CLOCK_MONOTONIC in nanoseconds (std::chrono::steady_clock on Linux),
// the clock of Frame::received_ns, so audio and marker frames can be laid on one time line.
// "Samples" counts per-channel samples (frames of interleaved audio), never individual floats.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace facecap::acq {

struct AudioFormat {
  int rate_hz = 48000;
  int channels = 2;
  std::vector<std::string> channel_names;  // one per channel ("front-left", …); may be empty
};

struct AudioBlock {
  // Running per-channel sample counter since the stream started. Consecutive blocks are
  // contiguous (next.first_sample == first_sample + frames()) unless samples were lost, so a gap
  // from an overrun or a reconnection shows as a jump of exactly the samples lost.
  std::uint64_t first_sample = 0;
  // CLOCK_MONOTONIC time at which the block's FIRST sample was captured (not when the block reached
  // the consumer): the data's arrival time minus what was buffered before it, on a clock model that
  // keeps the least-delayed arrivals (pulse_source.h), so scheduling delays do not move it.
  std::int64_t host_ns = 0;
  int channels = 0;
  std::vector<float> samples;  // interleaved, channels × frames()
  std::int64_t frames() const { return channels > 0 ? static_cast<std::int64_t>(samples.size()) / channels : 0; }
};

enum class AudioState { kConnecting, kStreaming, kStalled, kDisconnected, kFinished };
const char* ToString(AudioState state);

struct AudioStatus {
  AudioState state = AudioState::kConnecting;
  std::string message;                // why the state changed (error text naming server and source, …)
  std::uint64_t blocks_received = 0;  // blocks queued (including ones later dropped)
  std::uint64_t samples_received = 0; // per-channel samples captured
  std::uint64_t samples_lost = 0;     // dropped by the full queue, PulseAudio holes, reconnection gaps
  double latency_ms = 0.0;            // capture of the newest sample read → reading it, last read
  std::uint64_t status_sequence = 0;  // increments on every change of state or message
};

struct AudioSourceOptions {
  int rate_hz = 48000;
  int channels = 2;
  std::string server;             // e.g. "unix:/run/…/native"; "" = libpulse's default server
  int fragment_ms = 10;           // block length (and PulseAudio fragment size)
  int queue_ms = 2000;            // queue bound; older blocks are dropped beyond it
  int connect_timeout_ms = 3000;  // one connection attempt never waits longer
  int stall_timeout_ms = 500;     // no data for this long while streaming = kStalled
  int reconnect_max_ms = 5000;    // reconnection backoff grows from 250 ms up to this
  // Throws OptionsError naming the field and rule.
  void Check() const;
};

class AudioSource {
 public:
  virtual ~AudioSource() = default;
  // Starts the I/O thread (connect, open the record stream). Server and stream problems appear in
  // status() (kDisconnected + message, retried with backoff), never as exceptions.
  virtual void Start() = 0;
  // Stops the thread and closes the stream; idempotent. Queued blocks stay readable.
  virtual void Stop() = 0;
  // The next block, waiting up to `timeout`; nullopt on timeout or once stopped and drained.
  virtual std::optional<AudioBlock> NextBlock(std::chrono::milliseconds timeout) = 0;
  virtual AudioStatus status() const = 0;
  // The delivered format (the requested rate and channels; PulseAudio converts to them).
  virtual AudioFormat format() const = 0;
};

// Opens "pulse://SOURCE" (a PulseAudio source name such as "fcsink.monitor", or "default" for the
// server's default source). Does not connect yet. Throws OptionsError for a bad URL (naming it and
// the schemes known) or bad options.
std::unique_ptr<AudioSource> OpenAudioSource(const std::string& url, const AudioSourceOptions& options = {});

struct AudioSinkStatus {
  std::uint64_t frames_written = 0;   // per-channel samples accepted by Write()
  std::uint64_t underruns = 0;        // times the server ran out of data to play
  double latency_ms = 0.0;            // a sample written now is heard this much later
  // When the next written sample will be played (CLOCK_MONOTONIC), as of the last Write/Drain.
  // Sample n (< frames_written) plays at next_sample_host_ns − (frames_written − n) / rate.
  std::int64_t next_sample_host_ns = 0;
};

struct AudioSinkOptions {
  std::string server;           // "" = libpulse's default server
  int buffer_ms = 50;           // how far Write() may run ahead of playback
  int fragment_ms = 10;         // refill granularity
  int open_timeout_ms = 3000;   // connecting and creating the stream
  int stall_timeout_ms = 2000;  // Write/Drain throw when the server takes nothing for this long
  void Check() const;           // throws OptionsError naming the field and rule
};

// Playback for one writing thread (no internal thread: Write() runs the client's event loop).
class AudioSink {
 public:
  virtual ~AudioSink() = default;
  virtual AudioFormat format() const = 0;
  // Queues interleaved samples (a multiple of format().channels), blocking until all of them fit
  // in the buffer, i.e. at real-time pace once the buffer is full. Playback starts when the buffer
  // first fills (or at Drain). Throws IoError when the server goes away or stalls.
  virtual void Write(std::span<const float> interleaved) = 0;
  // Blocks until everything written has been played (bounded by the buffered audio plus the stall
  // timeout). Throws IoError as Write does.
  virtual void Drain() = 0;
  virtual AudioSinkStatus status() const = 0;
};

// Opens "pulse://SINK" ("default" = the server's default sink) for `format` (rate and channels;
// channel_names are ignored). Throws OptionsError for a bad URL or options, IoError naming the
// server and the sink when the server is unreachable or has no such sink (within open_timeout_ms).
std::unique_ptr<AudioSink> OpenAudioSink(const std::string& url, const AudioFormat& format,
                                         const AudioSinkOptions& options = {});

// The device name of a "pulse://NAME" URL ("" for pulse://default). Throws OptionsError naming the
// URL and the schemes known; `what` is "source" or "sink" for the message.
std::string ParsePulseUrl(const std::string& url, const char* what);

}  // namespace facecap::acq

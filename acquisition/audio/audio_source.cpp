#include "acquisition/audio/audio_source.h"

#include "acquisition/audio/pulse_sink.h"
#include "acquisition/audio/pulse_source.h"
#include "core/error.h"
#include "core/options.h"

namespace facecap::acq {
namespace {

// PulseAudio's own limits (PA_RATE_MAX, PA_CHANNELS_MAX), so a bad value fails here, by name.
constexpr int kMaxRateHz = 384000;
constexpr int kMaxChannels = 32;

}  // namespace

const char* ToString(AudioState state) {
  switch (state) {
    case AudioState::kConnecting: return "connecting";
    case AudioState::kStreaming: return "streaming";
    case AudioState::kStalled: return "stalled";
    case AudioState::kDisconnected: return "disconnected";
    case AudioState::kFinished: return "finished";
  }
  return "?";
}

void AudioSourceOptions::Check() const {
  const char* owner = "AudioSourceOptions";
  CheckOption(rate_hz >= 1000 && rate_hz <= kMaxRateHz, owner, "rate_hz", rate_hz, "must be in [1000, 384000]");
  CheckOption(channels >= 1 && channels <= kMaxChannels, owner, "channels", channels, "must be in [1, 32]");
  CheckOption(fragment_ms >= 1 && fragment_ms <= 1000, owner, "fragment_ms", fragment_ms, "must be in [1, 1000]");
  CheckOption(queue_ms >= fragment_ms, owner, "queue_ms", queue_ms, "must be >= fragment_ms");
  CheckOption(connect_timeout_ms >= 1, owner, "connect_timeout_ms", connect_timeout_ms, "must be >= 1");
  CheckOption(stall_timeout_ms >= 1, owner, "stall_timeout_ms", stall_timeout_ms, "must be >= 1");
  CheckOption(reconnect_max_ms >= 250, owner, "reconnect_max_ms", reconnect_max_ms, "must be >= 250");
}

void AudioSinkOptions::Check() const {
  const char* owner = "AudioSinkOptions";
  CheckOption(buffer_ms >= 2 && buffer_ms <= 10000, owner, "buffer_ms", buffer_ms, "must be in [2, 10000]");
  CheckOption(fragment_ms >= 1 && fragment_ms <= buffer_ms, owner, "fragment_ms", fragment_ms,
              "must be in [1, buffer_ms]");
  CheckOption(open_timeout_ms >= 1, owner, "open_timeout_ms", open_timeout_ms, "must be >= 1");
  CheckOption(stall_timeout_ms >= 1, owner, "stall_timeout_ms", stall_timeout_ms, "must be >= 1");
}

std::string ParsePulseUrl(const std::string& url, const char* what) {
  const std::string_view scheme = "pulse://";
  if (url.compare(0, scheme.size(), scheme) != 0)
    throw OptionsError("unknown audio " + std::string(what) + " \"" + url + "\": use pulse://NAME (a PulseAudio " + what +
                       ", e.g. pulse://default" + (std::string_view(what) == "source" ? " or pulse://SINK.monitor" : "") +
                       "; `facecap devices` lists them)");
  const std::string name = url.substr(scheme.size());
  if (name.empty())
    throw OptionsError("audio URL \"" + url + "\" names no " + what + ": use pulse://NAME or pulse://default");
  if (name.find_first_of("/?#") != std::string::npos || name.find_first_of(" \t\n") != std::string::npos)
    throw OptionsError("audio URL \"" + url + "\": \"" + name + "\" is not a PulseAudio " + what + " name");
  return name == "default" ? std::string() : name;
}

std::unique_ptr<AudioSource> OpenAudioSource(const std::string& url, const AudioSourceOptions& options) {
  std::string source = ParsePulseUrl(url, "source");
  return std::make_unique<PulseAudioSource>(std::move(source), options);
}

std::unique_ptr<AudioSink> OpenAudioSink(const std::string& url, const AudioFormat& format,
                                         const AudioSinkOptions& options) {
  std::string sink = ParsePulseUrl(url, "sink");
  CheckOption(format.rate_hz >= 1000 && format.rate_hz <= kMaxRateHz, "AudioFormat", "rate_hz", format.rate_hz,
              "must be in [1000, 384000]");
  CheckOption(format.channels >= 1 && format.channels <= kMaxChannels, "AudioFormat", "channels", format.channels,
              "must be in [1, 32]");
  return std::make_unique<PulseAudioSink>(url, std::move(sink), format, options);
}

}  // namespace facecap::acq

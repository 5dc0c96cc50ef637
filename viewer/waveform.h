#pragma once
// The take's audio for the timeline: a min/max envelope per channel (what a waveform display
// needs at any zoom down to 1 ms), cut to the take from takes/<id>/audio.wav (after prep) or from
// the recording through the take's sync.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "prep/prep_take.h"
#include "viewer/take_document.h"

namespace facecap::viewer {

struct Envelope {
  std::string name;
  double buckets_per_s = 1000.0;
  std::vector<float> min, max;  // bucket k covers take time [k, k+1) / buckets_per_s
  // Min and max over take time [t0, t1) (s); {0, 0} outside the audio.
  std::pair<float, float> Range(double t0_s, double t1_s) const;
};

// The speech channel as 16-bit PCM for playback (viewer/audio_playback.h). 16 bits halve the
// memory of floats (an hour at 48 kHz is 330 MB) and are what every audio output accepts.
struct SpeechPcm {
  double rate_hz = 0.0;   // samples per second of the source (the device clock, not take time)
  double start_s = 0.0;   // take time of samples[0]
  std::vector<std::int16_t> samples;
};

struct TakeAudio {
  std::string source;  // shown in the UI
  double duration_s = 0.0;
  std::vector<Envelope> channels;
  // The speech channel inside the take, shared (TakeAudio is copied between threads and panels).
  std::shared_ptr<const SpeechPcm> speech;
};

// Envelope of `count` samples read with `stride` (interleaved audio) from `samples`, sample 0 at
// take time `start_s` (may be negative: the part before frame 0 is cut).
Envelope MakeEnvelope(const float* samples, std::int64_t count, std::int64_t stride, double rate_hz, double start_s,
                      double buckets_per_s = 1000.0);

// `count` samples read with `stride` from `samples` as PCM, sample 0 at take time `start_s`.
std::shared_ptr<const SpeechPcm> MakeSpeechPcm(const float* samples, std::int64_t count, std::int64_t stride,
                                               double rate_hz, double start_s);

// Reads the take's audio; nullopt with `note` when there is none. Throws facecap::Error when a
// file exists but cannot be read. Safe on a worker thread.
std::optional<TakeAudio> LoadTakeAudio(const prep::SessionContext& context, const TakeData& take, std::string* note);

}  // namespace facecap::viewer

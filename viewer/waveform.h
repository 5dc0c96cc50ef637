#pragma once
// The take's audio for the timeline: a min/max envelope per channel (what a waveform display
// needs at any zoom down to 1 ms), cut to the take from takes/<id>/audio.wav (after prep) or from
// the recording through the take's sync.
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

struct TakeAudio {
  std::string source;  // shown in the UI
  double duration_s = 0.0;
  std::vector<Envelope> channels;
};

// Envelope of `count` samples read with `stride` (interleaved audio) from `samples`, sample 0 at
// take time `start_s` (may be negative: the part before frame 0 is cut).
Envelope MakeEnvelope(const float* samples, std::int64_t count, std::int64_t stride, double rate_hz, double start_s,
                      double buckets_per_s = 1000.0);

// Reads the take's audio; nullopt with `note` when there is none. Throws facecap::Error when a
// file exists but cannot be read. Safe on a worker thread.
std::optional<TakeAudio> LoadTakeAudio(const prep::SessionContext& context, const TakeData& take, std::string* note);

}  // namespace facecap::viewer

#pragma once
// Pitch-preserving time-scale modification by WSOLA (waveform-similarity overlap-add; Verhelst and
// Roelands 1993): the output is built from Hann-windowed frames at a fixed synthesis hop of half a
// window; each frame is copied from the input near the place the time map asks for, shifted within
// ±search to the position whose waveform best continues the frame before it (highest normalised
// cross-correlation of its first half with the input that followed the previous frame's first
// half, which is what that frame's second half holds). Periods are copied whole,
// never resampled, so pitch and spectrum stay and only the durations change. Used by the realistic
// actor to give espeak-ng's audio the phone durations the actor draws (sim/phone_timing.h).
#include <cstdint>
#include <span>
#include <vector>

namespace facecap::sim {

struct TimeStretchOptions {
  double window_s = 0.025;  // Hann window; the synthesis hop is half of it (the windows sum to 1)
  double search_s = 0.010;  // a frame may come from up to this far from its nominal input position
  // Throws OptionsError naming the field: window_s in [0.005, 0.1], search_s in [0, window_s].
  void Check() const;
};

// Time-scales `input` (mono, `rate_hz`) piecewise: the stretch of input samples
// [input_bounds[k], input_bounds[k+1]) becomes output samples [output_bounds[k], output_bounds[k+1]),
// each segment stretched uniformly. Both bound lists ascend strictly, have the same size ≥ 2, start
// at 0, and input_bounds.back() = input.size(); the output has output_bounds.back() samples. Content
// lands within about one hop (window_s / 2) of where the bounds put it (the search moves frames by
// up to search_s). Throws OptionsError for bad options, Error for bounds that break these rules.
std::vector<float> StretchSegments(std::span<const float> input, double rate_hz,
                                   std::span<const std::int64_t> input_bounds,
                                   std::span<const std::int64_t> output_bounds, const TimeStretchOptions& options = {});

// The whole of `input` stretched uniformly to `output_samples` samples.
std::vector<float> TimeStretch(std::span<const float> input, double rate_hz, std::int64_t output_samples,
                               const TimeStretchOptions& options = {});

}  // namespace facecap::sim

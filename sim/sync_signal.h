#pragma once
// The tracker's sync output as an audio recorder stores it in its second channel: a pulse per
// captured frame (or SMPTE LTC timecode), band-limited by the recorder's input stage, AC-coupled
// (so flat tops droop and the baseline wanders back to zero) and noisy.
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace facecap::sim {

struct SmpteTimecode {
  int hours = 0, minutes = 0, seconds = 0, frames = 0;
  std::string ToString() const;  // "HH:MM:SS:FF"
  // This timecode plus `count` frames at `fps` (wraps at 24 h).
  SmpteTimecode Plus(std::int64_t count, int fps) const;
};

struct SyncSignalOptions {
  double amplitude = 0.5;             // full-scale fraction of a pulse before filtering
  double pulse_width_fraction = 0.25; // of one frame period
  bool inverted = false;              // negative-going pulses
  double lowpass_hz = 8000.0;         // recorder band limit (one pole)
  double highpass_hz = 20.0;          // AC coupling (one pole)
  double noise_rms = 0.005;           // white noise, full-scale units
  int ltc_fps = 30;                   // LTC frame rate: 24, 25 or 30
  void Check() const;
};

// Adds one rectangular pulse per frame start time (audio seconds) into `channel` at `rate_hz`.
// Edges are placed with sub-sample accuracy (fractional first and last samples), so detectors
// can be tested to better than a sample.
void AddFramePulses(std::span<const double> frame_times_s, double frame_period_s, double rate_hz,
                    const SyncSignalOptions& options, std::vector<float>& channel);

// Adds SMPTE LTC (libltc) from audio time `start_s` for `duration_s` (tracker seconds), starting
// at `start`. The timecode runs on the tracker's clock, which the recorder sees `drift_ppm` fast.
void AddLtc(double start_s, double duration_s, const SmpteTimecode& start, double rate_hz, double drift_ppm,
            const SyncSignalOptions& options, std::vector<float>& channel);

// The recorder: one-pole low-pass, one-pole high-pass (AC coupling), then white noise.
void ApplyRecorderChain(double rate_hz, const SyncSignalOptions& options, std::mt19937_64& rng,
                        std::vector<float>& channel);

}  // namespace facecap::sim

#pragma once
// What a phonetician reads under the waveform: a broadband spectrogram and the intensity contour,
// computed as Praat computes them (Sound: To Spectrogram… and Sound: To Intensity…, with Praat's
// defaults), so that a label editor shows what Praat would show for the same sound.
//
// Both are evaluated at requested times (a display asks for one value per pixel column of the view,
// so the cost follows the screen, not the length of the recording). Samples are 16-bit PCM read as
// Praat reads a WAV file: x = s / 32768, in pascal.
//
// Spectrogram (Praat's "Gaussian" window): the window spans 2 × window_length around t, shaped
// w(u) = (e^{−48 (u − ½)²} − e^{−12}) / (1 − e^{−12}) for u ∈ [0, 1] over that span; the power
// spectral density |X(f)|² · 2 / (Σ w² · rate) (Pa²/Hz, one-sided) is given in dB re (2·10⁻⁵ Pa)²/Hz
// for frequencies 0 … max_frequency_hz. (Praat's own Spectrogram values lie a constant ≈ 38 dB
// above these densities, its normalisation; the pattern a display shows agrees within 3 dB:
// tests/core/acoustics_test.cpp runs Praat on the same sound.) Samples outside the sound count as
// silence, so the display stays defined up to its edges; times outside the sound are NaN. The FFT is zero-padded to at least `rate / max_bin_hz`
// points, so the display has fine frequency steps even for a 5 ms window.
//
// Intensity: a Kaiser window (β = 20) of 3.2 / pitch_floor_hz seconds around t; the window's
// weighted mean is subtracted (Praat's "subtract mean pressure") and the weighted mean square is
// given in dB re (2·10⁻⁵ Pa)². A 1 Pa RMS sine is 93.98 dB. Times whose window does not lie wholly
// inside the samples are NaN (Praat's undefined), as are non-finite requested times. Against Praat
// on the same sound: median difference < 0.01 dB.
#include <cstdint>
#include <span>
#include <vector>

namespace facecap::core {

struct SpectrogramOptions {
  double window_length_s = 0.005;   // Praat's default "window length" (broadband)
  double max_frequency_hz = 5000.0; // Praat's default "view range" top
  double max_bin_hz = 25.0;         // zero-padding: FFT bins at most this far apart
  // Throws OptionsError naming the field: window_length_s in (0, 1], max_frequency_hz > 0,
  // max_bin_hz > 0.
  void Check() const;
};

struct Spectra {
  int bins = 0;               // bins per time: frequencies k · bin_hz, k = 0 … bins − 1
  double bin_hz = 0.0;
  std::vector<float> db;      // times × bins, row-major; NaN rows for times outside the sound
  float At(std::size_t time, int bin) const { return db[time * static_cast<std::size_t>(bins) + bin]; }
};

// The spectra at take times `times_s` of `pcm` sampled at `rate_hz`, sample 0 at take time
// `start_s`. Throws OptionsError for bad options or a rate that is not positive.
Spectra SpectraAt(std::span<const std::int16_t> pcm, double rate_hz, double start_s, std::span<const double> times_s,
                  const SpectrogramOptions& options = {});

struct IntensityOptions {
  double pitch_floor_hz = 100.0;  // Praat's default "minimum pitch"
  bool subtract_mean = true;
  // Throws OptionsError naming the field: pitch_floor_hz in [1, 10000].
  void Check() const;
};

// Intensity (dB) at take times `times_s`; NaN where the window leaves the samples.
std::vector<float> IntensityAt(std::span<const std::int16_t> pcm, double rate_hz, double start_s,
                               std::span<const double> times_s, const IntensityOptions& options = {});

}  // namespace facecap::core

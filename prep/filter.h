#pragma once
// Low-pass filtering: a zero-phase Butterworth low-pass (forward-backward, as SciPy's
// sosfiltfilt with odd-extension padding and steady-state initial conditions) applied per
// coordinate to each contiguous run of present samples, so the filter never smears across a gap
// that stayed missing and never invents values in it.
//
// Which samples are touched
//   On `take.head` when it exists, else on `take.lab`. A run is a maximal stretch of frames where
//   the marker is present and not kInvalid (measured or filled samples alike; kInvalid samples are
//   neither changed nor used). Runs no longer than the padding length (FiltFiltPadLength, 9 frames
//   for order 2) cannot be padded and are left as they are. In the head frame the lab samples are
//   then recomputed from the filtered head samples through the frame's head pose
//   (lab = R·head + t) where the pose is valid, so the two frames stay consistent; lab samples
//   without a valid pose keep their values.
#include <complex>
#include <cstdint>
#include <span>
#include <vector>

#include "prep/prep_take.h"

namespace facecap::prep {

struct FilterOptions {
  int order = 2;  // Butterworth order of one pass, 1..8 (filtfilt doubles the effective order)
  // 12 Hz: speech articulation puts nearly all its energy below ~10 Hz (syllable rates of 4–7 Hz,
  // lip and jaw movement bandwidths under 10–12 Hz), while the tracker's white noise spreads evenly
  // up to Nyquist (30 Hz at 60 Hz), so this keeps fast plosive lip releases and removes roughly
  // 60 % of the noise power. Must be below Nyquist of the take's rate.
  double cutoff_hz = 12.0;

  // Throws OptionsError naming the field. With rate_hz > 0 also checks cutoff_hz < rate_hz / 2.
  void Check(double rate_hz = 0.0) const;
};

struct FilterSummary {
  int runs_filtered = 0;
  int runs_too_short = 0;               // left unfiltered
  std::int64_t samples_filtered = 0;    // marker samples (not coordinates)
  std::int64_t samples_unfiltered = 0;  // present samples in runs too short
  bool head_frame = false;
  std::int64_t lab_samples_updated = 0;  // lab samples recomputed from the filtered head frame
  double rms_change_mm = 0.0;           // RMS of the 3D change over the filtered samples
};

// Filters one take in place (see the header comment) and appends a "filter" history entry.
// Throws OptionsError for bad options (including cutoff_hz >= Nyquist of the take) and Error when
// the take has no frame rate or `take.head` does not match `take.lab` in shape.
FilterSummary RunFilter(PrepTake& take, const SessionContext& context, const FilterOptions& options);

// One second-order section in transposed direct form II, a0 = 1 (a first-order section has
// b2 = a2 = 0).
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};

// Digital Butterworth low-pass of `order` (1..8) by the bilinear transform with the cutoff
// pre-warped, so the −3 dB point is exactly at cutoff_hz; unit gain at DC. Requires
// 0 < cutoff_hz < rate_hz / 2 (FACECAP_CHECK: callers validate options first).
std::vector<Biquad> DesignButterworthLowPass(int order, double cutoff_hz, double rate_hz);

// H(e^{iω}) of the cascade at frequency f_hz.
std::complex<double> FrequencyResponse(std::span<const Biquad> sections, double f_hz, double rate_hz);

// One causal pass with the given per-section states (2 per section), updated in place.
void SosFilter(std::span<const Biquad> sections, std::span<double> x, std::span<double> state);

// SciPy's default padding for sosfiltfilt: 3·(2·sections + 1 − trailing zero coefficients).
int FiltFiltPadLength(std::span<const Biquad> sections);

// Zero-phase forward-backward filtering with odd-extension padding of FiltFiltPadLength samples
// and steady-state initial conditions scaled to the first sample of each pass (SciPy sosfiltfilt).
// Requires x.size() > FiltFiltPadLength(sections).
std::vector<double> FiltFilt(std::span<const Biquad> sections, std::span<const double> x);

}  // namespace facecap::prep

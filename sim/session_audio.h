#pragma once
// The session's timeline and its audio: when each capture happened on the tracker's clock, where
// it landed in which audio file (the recorder's clock starts at an unknown offset and drifts by a
// few ppm), the speech and sync channels of every audio file, and what a forced aligner run on
// each file would report.
#include <random>
#include <vector>

#include "core/annotation.h"
#include "sim/aligner_errors.h"
#include "sim/session_writer.h"
#include "sim/simulated_take.h"
#include "sim/simulator.h"

namespace facecap::sim {

struct SessionClock {
  double drift_ppm = 0.0;        // recorder clock rate error relative to the tracker
  double offset_s = 0.0;         // audio time of the tracker's clock zero (session file)
  SmpteTimecode timecode_zero;   // timecode at the tracker's clock zero
  // Audio time of tracker time `t` in a file whose tracker-time origin maps to `offset_s`.
  double AudioTime(double tracker_s, double file_offset_s) const {
    return file_offset_s + tracker_s * (1.0 + 1e-6 * drift_ppm);
  }
};

// Assigns capture times, audio files, offsets and timecodes to `takes` (in order).
SessionClock PlanSession(const SimulationOptions& options, std::vector<SimulatedTake>& takes, std::mt19937_64& rng);

// Renders every audio file: channel 0 speech, channel 1 the sync signal through the recorder chain.
std::vector<SessionAudio> RenderAudio(const SimulationOptions& options, const SessionClock& clock,
                                      const std::vector<SimulatedTake>& takes, std::mt19937_64& rng);

// Words and phones of every capture in `audio`, in that file's own time, with the boundary error
// of a forced aligner (uniform ±jitter, order kept) and its larger mistakes (sim/aligner_errors.h;
// AlignerErrorOptions::None() for none).
core::Annotation AlignerLabels(const SessionAudio& audio, const SessionClock& clock, double jitter_s,
                               const AlignerErrorOptions& errors, std::mt19937_64& rng);

}  // namespace facecap::sim

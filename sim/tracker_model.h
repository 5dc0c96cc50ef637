#pragma once
// What an optical tracker does to the true marker positions: measurement noise, occlusion gaps
// (lips and chin during wide openings, the far side of the face during head turns), dropped
// frames, and — for the unlabelled stream — broken trajectories, ghost markers and swapped
// fragments. Everything it does is recorded so tests can compare against it.
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "core/take.h"

namespace facecap::sim {

enum class GapLevel { kNone, kDefault, kHeavy };
const char* ToString(GapLevel level);
bool ParseGapLevel(const std::string& text, GapLevel& level);

struct TrackerOptions {
  double noise_mm = 0.2;            // σ of the isotropic Gaussian position noise
  GapLevel gaps = GapLevel::kDefault;
  double min_gap_s = 0.05, max_gap_s = 1.0;
  double drop_fraction = 0.002;     // share of frames the tracker drops entirely
  double ghost_rate_hz = 0.3;       // ghost trajectories per second (unlabelled stream)
  double swap_rate_hz = 0.1;        // fragment swaps between neighbouring markers per second (unlabelled)
  void Check() const;
};

struct GapRecord {
  int marker = 0;
  std::int64_t first_frame = 0;  // 0-based row in the take
  std::int64_t frames = 0;
  std::string cause;             // "mouth opening", "head turn"
};

struct TrackerLog {
  std::vector<GapRecord> gaps;
  std::vector<std::int64_t> dropped_frames;  // 0-based rows
};

// Per-frame context the occlusion model needs.
struct OcclusionContext {
  std::span<const double> mouth_opening_mm;  // per frame, ≥ 0
  std::span<const double> yaw_rad;           // per frame, head yaw (positive = face turns to its left)
  std::vector<int> mouth_markers;            // occluded by wide openings (lower lip, chin …)
  std::vector<int> left_markers, right_markers;  // hidden on the far side of a head turn
};

// Turns a take holding true lab positions into a measured one, in place: noise, residuals and
// camera masks on every sample, then gaps and dropped frames. Deterministic for a given generator.
TrackerLog ApplyTracker(core::Take& take, const OcclusionContext& context, const TrackerOptions& options,
                        std::mt19937_64& rng);

// One unlabelled trajectory and where it came from (marker −1 = ghost).
struct TrackTruth {
  std::string name;
  int marker = -1;
  std::int64_t first_frame = 0, frames = 0;
  // After a swap the track follows another marker from `switch_frame` on (else −1).
  int tail_marker = -1;
  std::int64_t switch_frame = -1;
};

// The unlabelled stream a tracker without an AIM model produces: each marker's trajectory broken
// at its gaps into unnamed fragments, a few fragments of neighbouring markers swapped, ghost
// trajectories near the face, all in shuffled order and named "U1", "U2", ….
core::Take MakeUnlabelled(const core::Take& labelled, const TrackerOptions& options, std::mt19937_64& rng,
                          std::vector<TrackTruth>* truth);

}  // namespace facecap::sim

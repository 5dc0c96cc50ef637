#pragma once
// Marker artefacts of a labelled take, found and repaired before the head frame
// (docs/prep-marker-artefacts.md). Three checks, in this order, each against a smooth prediction of a
// trajectory from its own samples on both sides (a cubic least-squares fit through the three
// samples before and the three after a window of a few frames) and the take's own robust noise
// scale (per marker, 1.4826 × the median absolute deviation of the one-frame prediction errors):
//   1. whole-face jumps (a calibration bump): the rigid motion of the whole marker set from one
//      frame to the next steps away from its running median and steps back within
//      ≤ jump_max_frames frames; in between, the common rigid motion of the markers against
//      their predictions is removed (the samples stay, corrected), since turning every marker of
//      a frame into a gap would also lose the head pose there;
//   2. label swaps: a boundary where exchanging the labels of two markers from that frame on
//      makes BOTH trajectories closer to their constant-velocity predictions (forwards and
//      backwards) by a clear margin, and turns the pair's relative vector round; each stretch
//      between such boundaries that points the pair the other way from the take's long stretches
//      and lasts ≤ swap_max_frames inside the take is exchanged back; and a swap into a gap: an
//      island of samples inside one marker's gap, lined up exactly with a gap of another marker
//      whose trajectory either side predicts it within the margin, goes back to that marker;
//   3. spikes: a sample or a run of ≤ spike_max_frames samples of one marker far from the
//      prediction of its neighbours on both sides (which themselves fit it well); those samples
//      become gaps (never invented: the gap filler fills them and its record shows it).
// On clean data nothing passes the thresholds: a take without artefacts comes out unchanged.
#include <cstdint>
#include <string>
#include <vector>

#include "core/take.h"
#include "prep/prep_take.h"

namespace facecap::prep {

struct MarkerArtefactOptions {
  bool enabled = true;             // false skips the checks (the take goes to the head frame as recorded)
  bool repair_jumps = true;
  int jump_max_frames = 4;         // longest whole-face jump looked for
  double jump_min_mm = 0.5;        // size of a jump's steps in and out (RMS displacement of 4 points 50 mm apart)
  double jump_k = 4;               // … and this many robust scales of the frame-to-frame motion's wobble
  double jump_min_share = 0.7;     // share of the markers with a usable prediction the common motion must explain
  bool repair_swaps = true;
  double swap_max_distance_mm = 30;  // only markers closer than this at the boundary are candidates
  double swap_margin_k = 10;       // both trajectories must improve by max(k × noise scale, swap_min_gain_mm)
  double swap_min_gain_mm = 3.0;
  int swap_max_frames = 60;        // a boundary without a second one within this many frames is left alone
  bool remove_spikes = true;
  int spike_max_frames = 5;        // longest spike looked for
  double spike_k = 8;              // a spike sample is this many noise scales (× the prediction's own noise gain) off
  double spike_min_mm = 1.5;       // … and at least this far
  double support_k = 4;            // the neighbours' own fit must be within this many noise scales (RMS)
  // Throws OptionsError naming the field ("marker_artefacts.spike_k = 0 must be > 0").
  void Check() const;
};

struct FoundArtefact {
  std::string kind;                // "jump", "swap", "spike"
  std::int64_t first_frame = 0;    // 0-based row
  std::int64_t frames = 0;
  std::vector<int> markers;        // columns of the take (jump: empty = every marker)
  double magnitude_mm = 0.0;       // jump: RMS displacement; swap: the smaller gain (into a gap: how far
                                   // the label jumped); spike: largest offset
};

struct MarkerArtefactSummary {
  int jumps = 0;
  std::int64_t jump_frames = 0;
  int swaps = 0;
  std::int64_t swap_frames = 0;
  int unpaired_swap_boundaries = 0;  // a swap start without an end within swap_max_frames (left as recorded)
  int spikes = 0;
  std::int64_t spike_samples = 0;    // samples made gaps
  std::int64_t changed_samples = 0;  // samples whose position changed or were removed
  double noise_scale_mm = 0.0;       // the take's robust noise scale (median over markers)
  std::vector<FoundArtefact> found;
};

// The checks on any labelled take (lab frame), in place.
MarkerArtefactSummary RepairMarkerArtefacts(core::Take& take, const MarkerArtefactOptions& options);

// The stage: RepairMarkerArtefacts on take.lab, and a "head" history entry ("step": "marker artefacts").
MarkerArtefactSummary RunMarkerArtefacts(PrepTake& take, const SessionContext& context,
                                         const MarkerArtefactOptions& options);

}  // namespace facecap::prep

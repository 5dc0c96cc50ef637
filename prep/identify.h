#pragma once
// Identify stage: gives every marker sample its layout label.
//
// Unlabelled takes (marker names are not the layout's, e.g. tracks "U1", "U2", … from a tracker
// without an AIM model): the neutral template of the layout is registered rigidly (rotation +
// translation, no scale) to the points of a good frame — RANSAC over distance-consistent
// template/point triples, refined by ICP with a gated global assignment — then every marker is
// tracked frame to frame forward and backward from there: predicted (constant velocity when
// seen in the previous frame, else the head's rigid motion applied to its last head-frame
// offset), gated, and assigned globally with the Hungarian solver. Points no marker takes
// (ghosts, reflections) are dropped. `take.lab` is replaced by a take with the layout's marker
// names in layout order: positions, residuals and camera masks of the assigned points, kMeasured,
// NaN elsewhere.
//
// Labelled takes: the same tracker runs over the recorded channels, with the recorded label as
// the starting assignment and a small penalty for leaving a channel. A label swap (two
// neighbouring markers whose trajectories jump and exchange) makes the swapped channels far from
// their own predictions and close to each other's, so the global assignment takes them back from
// that frame on; samples no prediction claims keep their recorded label, so a clean take comes
// out unchanged.
//
// Throws facecap::Error naming take and stage when no frame can be registered (a take without
// any point is not an error: it comes out empty), and OptionsError for bad options.
#include <string>
#include <vector>

#include "prep/prep_take.h"

namespace facecap::prep {

struct IdentifyOptions {
  // Gate around a marker's prediction (mm). QTM's rule: below half the closest marker spacing
  // (facial markers 10–20 mm apart → 5–8 mm), else neighbours swap.
  double gate_mm = 6.0;
  // Mean residual (mm) a rigid fit of the neutral template must reach to accept a registration.
  double registration_tolerance_mm = 8.0;
  // Tracks (unlabelled) shorter than this many frames are only taken when very close to a
  // prediction (half the gate): short tracks are mostly ghosts.
  double min_track_frames = 3;
  bool repair_swaps = true;  // labelled takes: detect and undo label swaps (false = leave as is)
  // Throws OptionsError naming the field: gate_mm in (0, 100], registration_tolerance_mm in
  // (0, 100], min_track_frames ≥ 0.
  void Check() const;
};

struct IdentifyMarkerSummary {
  std::string name;
  double labelled_fraction = 0.0;  // frames in which the marker got a sample / all frames
  double mean_cost_mm = 0.0;       // mean distance of its samples to their predictions (NaN if none)
};

struct IdentifySummary {
  bool was_unlabelled = false;
  int tracks_in = 0;                  // channels of the input take
  int ghosts_rejected = 0;            // input tracks of which no sample was given a label
  std::int64_t labelled_samples = 0;  // output samples that carry a label
  std::int64_t unlabelled_samples = 0;  // input samples left without a label (ghosts, outliers)
  int swaps_repaired = 0;             // labelled input: label swaps undone
  int registrations = 0;              // rigid registrations of the template (initial + re-registrations)
  double registration_residual_mm = 0.0;  // mean residual of the initial registration
  std::vector<IdentifyMarkerSummary> markers;  // layout order
};

// True when the take's marker names are not (mostly) the layout's: it needs labelling.
bool NeedsLabelling(const core::Take& take, const core::MarkerLayout& layout);

// Labels or repairs `take.lab` in place and appends an "identify" history entry.
IdentifySummary RunIdentify(PrepTake& take, const SessionContext& context, const IdentifyOptions& options);

}  // namespace facecap::prep

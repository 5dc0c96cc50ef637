#pragma once
// Gap filling: missing marker samples inside a take are filled from the marker's own neighbours
// (short gaps, PCHIP) or from the other markers' correlations (long gaps, PCA reconstruction in
// the manner of Gløersen & Federolf 2016, "PredictMissingMarkers"). Every filled sample carries
// kFilled instead of kMeasured so later stages and the studio can tell data from estimates.
//
// Which samples are touched
//   The stage works on `take.head` when it exists (head motion removed, so the face's
//   correlations are not masked by rigid head motion), else on `take.lab` (any marker set, e.g. a
//   body capture). In the head frame every filled sample is also mapped to `take.lab` through the
//   frame's `head_pose` (lab = R·head + t) when that pose is valid and the lab sample is missing.
//
//   A gap is a maximal run of a marker's frames that are not usable (missing, or flagged
//   kInvalid). Only the missing, non-invalid samples in it are filled; kInvalid samples are never
//   changed and never used as data. A gap is filled only when it has a usable sample on both sides
//   and lasts at most `max_gap_s`; gaps at the take's start or end stay missing, because neither
//   method can be anchored there without extrapolating (a PCA-only fill would leave an unchecked
//   offset), and the user can trim or re-record instead.
//
// Methods
//   PCHIP: Fritsch–Carlson monotone cubic through up to 3 usable samples either side (the
//   MoCap Toolbox fill). It never overshoots its anchors, but it only sees the marker itself.
//   In kAuto, gaps up to pchip_max_gap_s take PCHIP unless the take's correlations predict this
//   marker better at that gap length (checked on the complete frames: how far the PCA residual and
//   the raw trajectory each stray from the midpoint of their values half a gap either side). On
//   the simulator's lips, chin and brows (0.2 mm noise, 60 Hz) they do: PCHIP misses 0.1 s gaps by
//   0.31 mm RMS per coordinate (0.25 mm even without noise — speech moves the lips within 100 ms
//   in ways no neighbour-only cubic sees), the correlation fill by 0.19 mm. On uncorrelated
//   marker sets the check keeps PCHIP. Longer gaps always take the correlation fill when possible.
//   Correlation: the take's frames where every marker is usable are mean-centred and decomposed
//   (PCA; all coordinates are in mm so they are not z-scored — that would inflate the noise of
//   nearly static reference markers to the weight of the lips). The missing coordinates of a frame
//   are the probabilistic-PCA conditional mean given that frame's present coordinates (a ridge
//   projection onto the leading components). The prediction's error at the gap edges is measured
//   on up to 5 usable samples either side and removed by a linear blend of those residuals across
//   the gap — Vicon's pattern fill with the PCA model as donor — so there is no step at the edges.
//   When too few complete frames exist (or a gap frame has too few present markers), the gap
//   falls back to PCHIP.
#include <cstdint>
#include <span>
#include <vector>

#include "prep/prep_take.h"

namespace facecap::prep {

struct GapFillOptions {
  double pchip_max_gap_s = 0.1;  // kAuto: gaps up to this long are PCHIP's unless correlation wins
  double max_gap_s = 1.0;        // longer gaps stay missing (>= pchip_max_gap_s)
  enum class Method {
    kAuto,         // short gaps PCHIP unless correlation is better for the marker; long ones correlation
    kPchip,        // PCHIP for every gap up to max_gap_s
    kCorrelation,  // correlation for every gap up to max_gap_s (PCHIP when it is not possible)
  };
  Method method = Method::kAuto;
  int pca_components = 0;      // 0 = the fewest components that explain pca_variance
  double pca_variance = 0.99;  // in (0, 1]
  // The PCA needs at least this many complete frames (and more than the components used);
  // otherwise correlation gaps fall back to PCHIP.
  int min_complete_frames = 20;

  // Throws OptionsError naming the field ("gap_fill.max_gap_s = -1 must be >= 0").
  void Check() const;
};

struct GapFillSummary {
  int gaps = 0;                      // runs of missing samples with something fillable in them
  std::int64_t filled_samples = 0;   // marker samples filled (in the frame worked on)
  std::int64_t filled_by_pchip = 0;
  std::int64_t filled_by_correlation = 0;
  std::int64_t left_missing = 0;     // fillable samples left missing (too long, or at an edge)
  double filled_fraction = 0.0;      // filled / (filled + left_missing); 1 when nothing was missing
  // Additions beyond the brief, for the history entry and diagnostics.
  int gaps_filled = 0;
  int correlation_fallbacks = 0;     // gaps wanting correlation (kAuto: > pchip_max_gap_s) filled by PCHIP
  int pca_components = 0;            // used in this take (0 = no PCA built)
  int complete_frames = 0;           // frames the PCA was built on
  bool head_frame = false;           // worked on take.head
  std::int64_t lab_filled_samples = 0;  // head-frame fills mapped to take.lab
};

// Fills the gaps of one take in place (see the header comment) and appends a "gap_fill" history
// entry. Throws OptionsError for bad options and Error (naming the take and the stage) when the
// take has no frame rate or `take.head` does not match `take.lab` in shape.
GapFillSummary RunGapFill(PrepTake& take, const SessionContext& context, const GapFillOptions& options);

// Fritsch–Carlson monotone piecewise cubic Hermite interpolation (as MATLAB pchip / SciPy
// PchipInterpolator): `t` strictly increasing, same length as `y`, at least 1 point. Queries
// outside [t.front(), t.back()] extrapolate with the end pieces. One point gives a constant, two a
// line.
std::vector<double> Pchip(std::span<const double> t, std::span<const double> y, std::span<const double> t_query);

}  // namespace facecap::prep

#pragma once
// Gap filling: missing marker samples inside a take are filled, each gap by the method that the
// take itself shows to predict that marker best at that gap length. Every filled sample carries
// kFilled instead of kMeasured so later stages and the studio can tell data from estimates.
// docs/gap-filling.md has the method, the measurements and the reasons.
//
// Which samples are touched
//   The prep stage works on `take.head` when it exists (head motion removed, so the face's
//   correlations are not masked by rigid head motion), else on `take.lab` (any marker set, e.g. a
//   body capture). In the head frame every filled sample is also mapped to `take.lab` through the
//   frame's `head_pose` (lab = R·head + t) when that pose is valid and the lab sample is missing.
//   `FillTakeGaps` does the same on any take (`facecap fill`).
//
//   A gap is a maximal run of a marker's frames that are not usable (missing, or flagged
//   kInvalid). Only the missing, non-invalid samples in it are filled; kInvalid samples are never
//   changed and never used as data. A gap is filled only when it has a usable sample on both sides
//   and lasts at most `max_gap_s`; gaps at the take's start or end stay missing, because no method
//   can be anchored there without extrapolating, and the user can trim or re-record instead.
//
// Methods (each learns from the frames within `window_s` of the gap, or 10 gap lengths)
//   pchip:   Fritsch–Carlson monotone cubic through up to 3 usable samples either side (the MoCap
//            Toolbox fill); sees only the marker itself.
//   pca:     the marker and its donors (the markers usable over at least half of the gap) are
//            decomposed over the frames where all of them are usable (not only frames where every
//            marker is), in mm without z-scoring; the marker is the probabilistic-PCA conditional
//            mean given the donors present at each frame, so another marker's gap inside the window
//            costs only that marker's rows; edge residuals are blended linearly across the gap
//            (Gløersen & Federolf 2016 with MocapRecovery's edge correction, per gap).
//   rigid:   the rigid motion (Kabsch) of the 3 or 4 donors whose distance to the marker varies
//            least carries the marker from the last frame before the gap and from the first after.
//   pattern: one donor's trajectory plus the marker's offset from it, that offset blended linearly
//            from before the gap to after it (Vicon's pattern fill).
//   Frames where a method has nothing to predict from (a dropped frame: every marker missing) are
//   interpolated by PCHIP through the method's neighbouring predictions, so one dropped frame no
//   longer changes the method of the whole gap.
//
// The choice (kAuto)
//   For each gap, up to `validation_gaps` artificial gaps of the same length are cut where the
//   marker is known, each carrying the real gap's pattern of other missing markers, and every
//   candidate (PCHIP; PCA at each of several variance shares; rigid from the best 3 and 4 donors;
//   pattern from the best 2 donors) fills them, the PCA refitted without the validation gap's
//   frames. The candidate with the lowest 3-D RMSE fills the gap; PCHIP is one of the candidates,
//   so the chosen fill is never worse than PCHIP on those validation gaps. Gaps up to
//   `pchip_max_gap_s` are PCHIP's without a contest. When no validation gap fits in the take, the
//   PCA at `pca_variance` is used where possible, else PCHIP.
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "prep/prep_take.h"

namespace facecap::prep {

struct GapFillOptions {
  double pchip_max_gap_s = 0.05;  // gaps up to this long are PCHIP's without a validation contest
  double max_gap_s = 1.0;         // longer gaps stay missing (>= pchip_max_gap_s)
  enum class Method {
    kAuto,     // per gap, the candidate with the lowest validation error (PCHIP among them)
    kPchip,    // PCHIP for every gap up to max_gap_s
    kPca,      // PCA for every gap (its variance share chosen by validation); PCHIP where impossible
    kRigid,    // rigid-body fill from 3+ donors; PCHIP where impossible
    kPattern,  // pattern fill from one donor; PCHIP where impossible
    kCorrelation = kPca,  // the earlier name of kPca (the studio's gap manager)
  };
  Method method = Method::kAuto;
  // Only these markers' gaps are filled (names as in the take); empty = every marker. A name the
  // take does not have is an OptionsError naming it.
  std::vector<std::string> markers;
  // The donors of the rigid and pattern fills (names as in the take); empty = the best ones, ranked
  // by how steadily they move with the marker. Given, the rigid candidate carries the marker by
  // all of them (method rigid needs at least 3) and each is a pattern candidate; the gap's own
  // marker is skipped. The PCA keeps its own donors. A name the take does not have is an
  // OptionsError naming it.
  std::vector<std::string> donors;
  int pca_components = 0;  // > 0: a fixed number of components instead of validated variance shares
  // The PCA's variance share when it cannot be validated, and one of the shares validation tries
  // (with 0.99, 0.999 and 0.9999). 0.999, not 0.99: on facial data 0.99 keeps too few components
  // (docs/gap-filling.md).
  double pca_variance = 0.999;  // in (0, 1]
  int validation_gaps = 5;      // artificial gaps per real gap (>= 1)
  double window_s = 30.0;       // methods learn from the gap ± max(window_s, 10 gap lengths) (> 0)
  // The PCA needs at least this many frames where the marker and its donors are usable.
  int min_training_frames = 20;
  // Threads the gaps of one take are filled on (0 = every core). 1 in prep, whose takes already
  // run side by side; `facecap fill` uses every core.
  int threads = 1;

  // Throws OptionsError naming the field ("gap_fill.max_gap_s = -1 must be >= 0").
  void Check() const;
};

// "auto", "pchip", "pca", "rigid", "pattern" and back; ParseGapFillMethod throws OptionsError
// naming `option` for anything else.
const char* ToString(GapFillOptions::Method method);
GapFillOptions::Method ParseGapFillMethod(const std::string& text, const std::string& option = "gap_fill.method");

// What happened to one gap.
struct GapReport {
  std::string marker;
  std::int64_t first = 0;   // row of the gap's first frame in the take (0-based)
  std::int64_t frames = 0;  // its length in frames
  double seconds = 0.0;     // its length in seconds
  bool filled = false;
  std::string method;       // "pchip", "pca", "rigid", "pattern"; empty when not filled
  std::string detail;       // the variant: "19 components, 27 donors", "donors A B C", "donor A"
  int validation_gaps = 0;  // artificial gaps the choice was judged on
  std::int64_t validation_frames = 0;  // their length: the gap's, or down to a quarter of it in a short take
  // 3-D RMSE (mm) of the chosen method and of PCHIP on those validation gaps (NaN without them).
  double validation_rmse_mm = std::numeric_limits<double>::quiet_NaN();
  double pchip_validation_rmse_mm = std::numeric_limits<double>::quiet_NaN();
  std::string reason;       // why it was not filled, or why the method asked for was not used
};
nlohmann::json ToJson(const GapReport& report);

struct GapFillSummary {
  int gaps = 0;                      // runs of missing samples with something fillable in them
  std::int64_t filled_samples = 0;   // marker samples filled (in the frame worked on)
  std::int64_t filled_by_pchip = 0;
  std::int64_t filled_by_correlation = 0;  // by any method that uses other markers (pca + rigid + pattern)
  std::int64_t filled_by_pca = 0, filled_by_rigid = 0, filled_by_pattern = 0;
  std::int64_t left_missing = 0;     // fillable samples left missing (too long, or at an edge)
  double filled_fraction = 0.0;      // filled / (filled + left_missing); 1 when nothing was missing
  int gaps_filled = 0;
  int correlation_fallbacks = 0;     // gaps whose method (asked for, or chosen) was not possible: PCHIP instead
  int pca_components = 0;            // the most components a PCA fill of this take used (0 = none)
  int complete_frames = 0;           // frames where every marker is usable (diagnostic)
  bool head_frame = false;           // worked on take.head
  std::int64_t lab_filled_samples = 0;  // head-frame fills mapped to take.lab
  std::vector<GapReport> reports;    // one per gap, in marker then frame order
};

// Fills the gaps of one take in place (see the header comment) and appends a "gap_fill" history
// entry. Throws OptionsError for bad options (or a marker name the take lacks) and Error (naming
// the take and the stage) when the take has no frame rate or `take.head` does not match
// `take.lab` in shape.
GapFillSummary RunGapFill(PrepTake& take, const SessionContext& context, const GapFillOptions& options);

// The same fill on a plain take (any marker file), in its own frame. `name` names the take in
// errors. Throws as RunGapFill.
GapFillSummary FillTakeGaps(core::Take& take, const GapFillOptions& options, const std::string& name);

// Fritsch–Carlson monotone piecewise cubic Hermite interpolation (as MATLAB pchip / SciPy
// PchipInterpolator): `t` strictly increasing, same length as `y`, at least 1 point. Queries
// outside [t.front(), t.back()] extrapolate with the end pieces. One point gives a constant, two a
// line.
std::vector<double> Pchip(std::span<const double> t, std::span<const double> y, std::span<const double> t_query);

}  // namespace facecap::prep

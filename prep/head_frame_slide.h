#pragma once
// Sliding references (docs/head-frame.md, "Sliding references"): forehead references sit on skin that
// the frontalis and corrugator pull by millimetres; ear references move a little with the jaw.
// A slow slide of a few mm stays inside the bone tolerance and pulls the rigid fit. Worse, with
// references on the ears and the forehead only, the rotation about the ear-to-ear axis is fixed by
// the forehead alone, so down-weighting a sliding forehead cannot correct that rotation: something
// else off that axis must. This pass, run after the per-frame fit of prep/head_frame.cpp:
//
//  1. Measures each reference pair's distance against its neutral distance, smoothed over
//     ±window_s (a slide is smooth; noise averages out), with the noise scale taken from the take
//     itself (frame-to-frame differences, which a slow slide hardly touches). Frames where every
//     smoothed pair agrees within `threshold` × that scale are quiet and keep the per-frame fit.
//  2. Picks anchors: facial markers whose distances to at least two references hold over the take
//     (a nose tip, cheekbones, nostrils; not lips, nor brows that move), with their head-frame
//     position extrapolated to "no reference slid" as model (see ModelPosition in the .cpp).
//  3. Refits each other frame on the largest set of references that agree, ties (ears against
//     foreheads) broken by the anchors that agree with them, plus those anchors. Distances between
//     references and anchors are what tell a forehead that slid from a head that pitched.
//  4. Keeps the per-frame fit's pose and adds the refit's correction, smoothed over ±smoothing_s:
//     the refit pins the pose on fewer or weaker points, the slide it corrects is smooth.
// Without anchors step 3 still drops a reference that slid alone; two that slide together (both
// foreheads) are then indistinguishable from the two that did not. A take whose brows never rest
// leaves the anchors' model to an extrapolation, the weakest part (docs/head-frame.md gives figures).
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/marker_layout.h"
#include "core/take.h"
#include "prep/head_frame_slide_model.h"

namespace facecap::prep {

// Head-frame positions of facial markers given to the slide handling from outside the take, to
// place its anchors instead of the take's own extrapolation (docs/head-frame.md, "Session
// anchors"). HeadFrameModelBuilder learns one from a session's quiet frames — the planned fix for
// takes whose brows never rest; measured, it does worse than the take's own extrapolation on the
// realistic actor (each utterance's resting face moves the anchors between takes), so prep does
// not use it. The tests also pass the true positions, to measure what better anchors would give.
struct HeadFrameSessionModel {
  struct Marker {
    std::string name;
    Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // head frame
    std::int64_t quiet_frames = 0;                          // frames it was seen in
    int takes = 0;                                          // takes it was seen in
  };
  std::vector<Marker> markers;
  std::map<std::string, std::int64_t> take_frames;  // the takes it was learned from (id → frames)
  std::int64_t quiet_frames = 0;                    // quiet frames over all takes
  // Slide-model gains learned over the session (prep/head_frame_slide_model.h), per reference
  // name; a take run with them holds them instead of fitting its own. Empty: each take fits its own.
  std::map<std::string, detail::SlideGain> slide_gains;
  const Marker* Find(const std::string& name) const;
};

// Collects takes after RunHeadFrame (thread-safe Add), then Build()s the model: per marker and
// axis, the median over takes of each take's quiet-frame median, weighted by its quiet frames.
class HeadFrameModelBuilder {
 public:
  // `quiet`: per frame of take.head, true where the frame is valid and no reference slid
  // (HeadFrameSummary::quiet_frames). A marker counts in a take with at least 20 quiet frames of it.
  void Add(const std::string& take_id, const core::Take& head, const std::vector<bool>& quiet,
           const core::MarkerLayout& layout);
  // One take's slide-model fit (HeadFrameSummary::slide_model_*): Build() combines the takes'
  // gains per reference weighted by what each take says about them (its information matrix), so
  // a take whose brows sweep up and down outweighs one whose brows sit lowered throughout.
  void AddSlideGains(const std::vector<std::string>& references, const std::vector<detail::SlideGain>& gains,
                     const std::vector<Eigen::MatrixXd>& information);
  HeadFrameSessionModel Build() const;

 private:
  struct TakeMedian {
    Eigen::Vector3d position;
    std::int64_t frames;
  };
  mutable std::mutex mutex_;
  std::map<std::string, std::vector<TakeMedian>> per_marker_;
  std::map<std::string, std::int64_t> take_frames_;
  std::int64_t quiet_frames_ = 0;
  std::map<std::string, std::pair<Eigen::MatrixXd, Eigen::VectorXd>> gain_normal_;  // Σ I, Σ I·g per reference
};

}  // namespace facecap::prep

namespace facecap::prep::detail {

struct SlideOptions {
  double window_s = 0.05;           // half-width of the moving average over pair distances
  double threshold = 4.0;           // × the smoothed pair-distance noise
  double smoothing_s = 0.1;         // half-width of the moving average over the refit's correction
  double anchor_max_spread_mm = 0.5;  // RMS spread of an anchor's distance to two references over the take
  int min_references = 3;
};

struct SlideInput {
  const core::Take* lab = nullptr;
  const core::MarkerLayout* layout = nullptr;
  std::vector<int> reference_columns;          // take.lab column per reference, -1 when absent
  std::vector<Eigen::Vector3d> reference_neutral;  // head frame, mm
  Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic> accepted;  // frames × references: used by the per-frame fit
  Eigen::MatrixXd* pose = nullptr;             // frames × 12 lab_from_head (R row-major, t); NaN rows invalid (in/out)
  std::vector<double>* residual_mm = nullptr;  // per-frame RMS fit residual (in/out)
  // When given, an anchor's model position is the one given (its own regression only for markers
  // the model lacks).
  const HeadFrameSessionModel* session_model = nullptr;
};

struct SlideReport {
  double pair_noise_mm = 0.0;       // σ of one pair-distance sample, from frame-to-frame differences
  double threshold_mm = 0.0;        // smoothed pair deviation above which a pair disagrees
  std::int64_t sliding_frames = 0;  // valid frames with a disagreeing reference pair
  std::int64_t refitted_frames = 0; // … of those corrected (the rest had too few agreeing points)
  std::vector<std::int64_t> dropped_samples;  // per reference: samples left out of the refit
  std::vector<std::string> anchors;           // facial markers used as anchors
  std::vector<double> anchor_spread_mm;       // their distance spread to the second-stillest reference
  std::vector<std::int64_t> changed;          // frames whose pose was replaced
  std::vector<bool> quiet;                    // per frame: valid, and every reference pair agrees
  int session_anchors = 0;                    // anchors placed by input.session_model
};

// Rewrites the pose (and the residual, now over the refit's points) of the frames it corrects,
// listed in `changed`; the caller maps the markers of those frames again.
SlideReport HandleSlidingReferences(const SlideInput& input, const SlideOptions& options);

}  // namespace facecap::prep::detail

#pragma once
// Head-motion removal: expresses every marker of a take in the head-fixed MPEG-4 frame.
//
// Per frame, the reference markers (layout role "reference": ears, forehead) that are present and
// agree with the layout's neutral reference configuration are fitted by a rigid transform without
// scale (Kabsch / Umeyama, closed form via a 3 × 3 SVD), from the neutral configuration (head
// frame, mm) to their lab positions. That gives lab_from_head; every marker is then mapped back by
// head_from_lab = lab_from_head⁻¹.
//
// Bone tolerance (QTM's term): the distance between two rigid reference markers cannot change, so
// a pair whose lab distance differs from its neutral distance by more than `bone_tolerance_mm`
// has at least one bad sample (wrong label, ghost, marker knocked loose). The reference taking
// part in the most violating pairs (ties: the larger summed violation) is dropped and the check
// repeated until every remaining pair agrees. A single displaced reference among four is thus
// always removed before the fit, so it cannot pull the pose.
//
// Head angles: yaw about head +y, pitch about head −x (positive = nose up), roll about head +z,
// composed as R_rel = Ry(yaw) · Rx(−pitch) · Rz(roll) — the simulator's convention
// (sim/head_motion.h). They are RELATIVE TO THE MEDIAN POSE OF THE TAKE, R_rel = R_medianᵀ · R,
// not to a lab "upright" pose, because prep cannot know how a real lab's axes sit relative to the
// actor; the median pose is reported in the summary so a caller can re-reference.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "prep/head_frame_slide.h"
#include "prep/prep_take.h"

namespace facecap::prep {

struct HeadFrameOptions {
  // Largest accepted change (mm) of a reference pair's distance from its neutral distance. QTM's
  // default bone tolerance is 5 mm; 3 mm is ≫ the 0.2–0.3 mm pair noise of a good capture yet well
  // below the centimetre-scale errors of swapped or ghost references.
  double bone_tolerance_mm = 3.0;
  // Fewest agreeing references a frame needs for a pose (3 is the minimum for a rigid fit).
  int min_references = 3;
  // Sliding references (prep/head_frame_slide.h): frames whose reference pair distances, smoothed
  // over ±slide_window_s, leave their neutral distances by more than slide_threshold × the take's
  // own smoothed pair-distance noise are refitted on the references and anchors that agree
  // (anchors: facial markers whose distance to two references varies by at most
  // anchor_max_spread_mm RMS over the take), and the refit's correction, smoothed over
  // ±slide_smoothing_s, is added to the per-frame pose.
  bool slide_handling = true;
  double slide_window_s = 0.05;
  double slide_threshold = 4.0;
  double slide_smoothing_s = 0.1;
  double anchor_max_spread_mm = 0.5;
  // Slide model (prep/head_frame_slide_model.h): in a take where at least 5 % of the frames slid,
  // each reference's slide is modelled as linear in the displacement of its `slide_model_drivers`
  // nearest facial markers within slide_model_driver_max_mm (the brows for a forehead; an ear has
  // none that near and stays rigid), the gains fitted with every frame's pose and the anchors'
  // positions; the modelled references then count as rigid in every frame.
  bool slide_model = true;
  int slide_model_drivers = 3;
  double slide_model_driver_max_mm = 40.0;
  // Session gains (prep/head_frame_session_gains.h; applied by RunPrep, not by RunHeadFrame): the
  // takes prepared together pool their fitted slide gains, and each take whose references slid is
  // posed again with the pooled gains held. Off: each take keeps its own gains.
  bool session_slide_gains = true;
  // Throws OptionsError naming the field: bone_tolerance_mm finite and > 0, min_references >= 3,
  // slide_window_s and slide_smoothing_s in [0, 2], slide_threshold finite and > 0,
  // anchor_max_spread_mm finite and >= 0, slide_model_drivers in [1, 10], slide_model_driver_max_mm
  // finite and > 0.
  void Check() const;
};

struct HeadFrameSummary {
  std::int64_t frames = 0;
  std::int64_t invalid_frames = 0;             // fewer than min_references agreeing references
  std::int64_t rejected_reference_samples = 0; // present references dropped by the bone tolerance
  int reference_markers = 0;                   // reference markers the layout defines
  double median_residual_mm = 0.0;             // over valid frames, per-frame RMS fit residual
  double p95_residual_mm = 0.0;
  double max_residual_mm = 0.0;
  double max_rotation_deg = 0.0;               // largest rotation away from the median pose
  Eigen::Matrix3d median_rotation = Eigen::Matrix3d::Identity();  // lab_from_head, angles' reference
  Eigen::Vector3d median_translation = Eigen::Vector3d::Zero();   // mm
  // Sliding references (all zero/empty with slide_handling off or when nothing slid).
  std::vector<std::string> reference_names;    // layout references with neutral positions, fit order
  double pair_noise_mm = 0.0;                  // σ of one reference pair distance (take's own)
  double slide_threshold_mm = 0.0;             // smoothed pair deviation counted as a slide
  std::int64_t sliding_frames = 0;             // valid frames with a reference pair beyond it
  std::int64_t slide_refitted_frames = 0;      // … corrected by a refit on the points that agree
  std::vector<std::int64_t> slide_dropped_samples;  // per reference (reference_names order)
  std::vector<std::string> anchors;            // facial markers that arbitrated
  int session_anchors = 0;                     // … of them placed by a given HeadFrameSessionModel
  std::vector<bool> quiet_frames;              // per frame: valid and no reference slid (HeadFrameModelBuilder)
  // Slide model (empty / zero when it did not run): per reference (reference_names order) its
  // drivers, fitted gain (rows x, y, z of the slide; columns the drivers' raise, lowering and d_x)
  // and RMS modelled slide over the take.
  std::int64_t slide_model_frames = 0;         // frames posed by the slide model
  std::vector<std::vector<std::string>> slide_model_drivers;
  std::vector<Eigen::Matrix<double, 3, 3>> slide_model_gains;
  std::vector<double> slide_model_rms_mm;
  std::vector<Eigen::MatrixXd> slide_model_information;  // per reference (HeadFrameModelBuilder::AddSlideGains)
  bool slide_model_session_gains = false;      // the gains were the session model's, not fitted here
  // Anchors that move with the brows, left out where they moved (detail::FitSlideModel).
  std::vector<detail::SlideModelReport::CoupledAnchor> slide_model_coupled_anchors;
};

// Yaw, pitch, roll (rad) of a head-frame rotation R_rel = Ry(yaw) · Rx(−pitch) · Rz(roll).
// Pitch is in [−π/2, π/2]; yaw and roll in (−π, π].
Eigen::Vector3d HeadAnglesFromRotation(const Eigen::Matrix3d& rotation);
// The inverse: Ry(yaw) · Rx(−pitch) · Rz(roll).
Eigen::Matrix3d RotationFromHeadAngles(double yaw, double pitch, double roll);

// Reads take.lab (mm; names matched to the layout by name; layout references absent from the take
// count as missing) and context.layout (reference markers with neutral_mm). Writes:
//   take.head           same shape, names and flags as take.lab, positions in the head frame; on
//                       invalid frames every sample is NaN and flagged kInvalid; reference samples
//                       rejected by the bone tolerance keep their position and get kInvalid
//   take.head_pose      frames × 12: lab_from_head, R row-major then t (mm); NaN rows when invalid
//   take.head_angles    frames × 3: yaw, pitch, roll (rad) relative to the median pose; NaN when invalid
//   take.head_residual_mm  per-frame RMS distance (mm) between fitted and measured references
//                       (and anchors, in frames refitted for sliding references)
// and appends a "head frame" history entry. Samples flagged kInvalid in take.lab are not used as
// references. Throws OptionsError for bad options; Error naming the take and the stage when the
// layout has fewer than 3 reference markers with neutral positions, when they are collinear, when
// the take's point unit is not mm, or when no frame has enough agreeing references.
HeadFrameSummary RunHeadFrame(PrepTake& take, const SessionContext& context, const HeadFrameOptions& options);
// The same with anchor positions given from outside the take (prep/head_frame_slide.h: learned
// from a session's quiet frames by HeadFrameModelBuilder, or the truth in tests): the anchors the
// model names are placed there instead of by the take's own extrapolation. Null = as above.
HeadFrameSummary RunHeadFrame(PrepTake& take, const SessionContext& context, const HeadFrameOptions& options,
                              const HeadFrameSessionModel* session_model);

}  // namespace facecap::prep

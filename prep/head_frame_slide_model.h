#pragma once
// A model of the reference markers' skin slide, learned from what the face shows
// (docs/head-frame.md, "Slide model"). The forehead skin slides because the frontalis and
// corrugator move the brows, and the brow markers are measured in every frame; the ear skin moves
// with the jaw. So each reference's head-frame displacement from its neutral position is modelled
// as linear in the head-frame displacement of its driver markers (the facial markers nearest to it
// in the layout, within a few cm: the brows for a forehead reference; an ear has none that near
// and stays rigid):
//
//   slide_i(t) = G_i · φ_i(t),  φ = [max(d_y, 0), min(d_y, 0), d_x],
//
// d the mean displacement of the drivers from their neutral positions (raise and lower get
// separate gains: the skin follows a raise further than a lowering; d_z is left out, since a pitch
// error moves the brows mostly along z and the gain would learn it). No slide when the drivers sit
// at their neutral positions: that is what pins a constant tilt that the anchors alone would absorb.
//
// The gains are not known; they are fitted per take (or given, learned over a session:
// HeadFrameModelBuilder::AddSlideGains) jointly with every frame's pose and the
// take's anchor positions (facial markers that hold still relative to the skull, whose resting
// position differs from take to take) by Gauss-Newton on all frames, the frames' poses eliminated
// by a Schur complement. Distances from the references to the anchors are what separate a slide
// from a nod: a slide that follows the brows moves the references relative to the anchors, a nod
// moves neither. The drivers' displacement is taken at the previous iteration's pose (the brows
// move with a pose error almost as the forehead does; the iteration contracts by about the gain).
// The corrected references then count as rigid in every frame.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/marker_layout.h"
#include "core/take.h"

namespace facecap::prep::detail {

// Columns of a gain matrix: what of the drivers' mean displacement the slide follows.
inline constexpr int kSlideFeatures = 3;  // raise (d_y > 0), lower (d_y < 0), squeeze (d_x)
using SlideGain = Eigen::Matrix<double, 3, kSlideFeatures>;

struct SlideModelOptions {
  int drivers = 3;       // facial markers nearest to a reference whose displacement drives its slide
  double driver_max_distance_mm = 40.0;  // … no further than this (a reference with none stays rigid)
  int iterations = 8;    // Gauss-Newton iterations (each re-reads the drivers at the new pose)
};

struct SlideModelInput {
  const core::Take* lab = nullptr;
  const core::MarkerLayout* layout = nullptr;
  std::vector<int> reference_columns;              // take.lab column per reference, -1 when absent
  std::vector<Eigen::Vector3d> reference_neutral;  // head frame, mm
  const Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic>* accepted = nullptr;  // frames × references
  std::vector<std::string> anchors;                // facial markers that hold still (prep/head_frame_slide.h)
  double coordinate_noise_mm = 0.0;                // σ of one marker coordinate (the take's own)
  Eigen::MatrixXd* pose = nullptr;                 // frames × 12 lab_from_head; NaN rows invalid (in/out)
  std::vector<double>* residual_mm = nullptr;      // per-frame RMS of the references about their model (out)
  // Gains given from outside the take (learned over the session, HeadFrameModelBuilder): per
  // reference, or empty to fit them here. Given gains are held; poses and anchors are still fitted.
  std::vector<SlideGain> given_gains;
};

struct SlideModelReport {
  bool fitted = false;                             // false: too little to fit, the pose is unchanged
  int iterations = 0;
  std::vector<std::vector<std::string>> drivers;   // per reference
  std::vector<SlideGain> gains;                    // per reference: rows x, y, z of the slide
  // Per reference: what the take says about its gain (the normal-equation block of its row-major
  // gain after the poses and anchors are eliminated, without the ridge): how to weigh this take's
  // gains against another's when a session learns them.
  std::vector<Eigen::Matrix<double, 3 * kSlideFeatures, 3 * kSlideFeatures>> gain_information;
  std::vector<double> slide_rms_mm;                // per reference: RMS modelled slide over the take
  std::vector<std::string> anchors;                // anchors the fit used
  // Anchors that move with the drivers' rise (the brows themselves, a nostril a raise carries):
  // their coupling (mm per mm of rise) and how many of their samples were left out for it.
  struct CoupledAnchor {
    std::string name;
    double mm_per_mm = 0.0;
    std::int64_t left_out = 0;
  };
  std::vector<CoupledAnchor> coupled_anchors;
  std::int64_t frames = 0;                         // frames refitted
};

SlideModelReport FitSlideModel(const SlideModelInput& input, const SlideModelOptions& options);

}  // namespace facecap::prep::detail

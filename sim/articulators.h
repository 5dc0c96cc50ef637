#pragma once
// The simulated actor's articulation, in a small set of articulatory parameters (mm) that drive
// the face: per viseme class a target for each oral articulator, per emotion a change of the
// articulation itself (gain, offsets, tempo, which articulators it favours), and a shape basis
// that turns parameter values into marker displacements in the head frame.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/emotion.h"
#include "core/marker_layout.h"

namespace facecap::sim {

enum Articulator : int {
  kJawOpen,        // chin drop, mm
  kLipSpread,      // each lip corner outward, mm
  kLipRound,       // protrusion and narrowing of the lips, mm
  kUpperLipRaise,  // mm
  kLowerLipRaise,  // lower lip towards the upper teeth (f, v), mm
  kLipPress,       // bilabial closure: lips pressed together, mm
  kCornerLift,     // smile, mm
  kBrowRaise,      // mm
  kBrowSqueeze,    // inner brows towards each other, mm
  kCheekLift,      // mm
  kNoseWrinkle,    // mm
  kArticulatorCount
};
inline constexpr int kOralArticulators = kLipPress + 1;  // the ones speech drives
const char* ArticulatorName(int articulator);

using ArticulatorVector = std::array<double, kArticulatorCount>;

// Per viseme class: the oral targets (others 0). Classes are looked up by the names of
// data/visemes/swedish25.json; unknown names get the neutral (schwa-like) target.
struct VisemeTargets {
  std::vector<ArticulatorVector> target;  // one per class
  std::vector<double> dominance;          // Cohen-Massaro magnitude A per class (how much the class insists)
  static VisemeTargets ForClasses(const std::vector<std::string>& class_names);
};

// How an emotion changes articulation and speech.
struct EmotionStyle {
  double articulation_gain = 1.0;   // scales oral movements (sad < 1: hypo-articulation)
  double jaw_gain = 1.0;            // extra scaling of the jaw (angry opens more)
  ArticulatorVector offset{};       // held posture (happy: spread + corner lift; angry: brows down …)
  double time_constant_scale = 1.0; // > 1: slower movements (sad)
  double stress_brow_mm = 0.0;      // eyebrow raise on stressed syllables (angry speech)
  double words_per_minute = 160.0;  // espeak speaking rate
  double pitch = 50.0;              // espeak pitch 0..100
  double pitch_range = 50.0;
  static EmotionStyle For(core::Emotion emotion);
};

// Time constants of the second-order generator per articulator, seconds.
ArticulatorVector ArticulatorTimeConstants();

// Marker displacement (head frame, mm) per unit of each articulator, for every marker of a
// layout, found by MPEG-4 feature point (markers without one, and reference markers, do not move).
class FaceShapeBasis {
 public:
  FaceShapeBasis() = default;
  explicit FaceShapeBasis(const core::MarkerLayout& layout);
  // Displacements of all markers (3 × marker count, x y z per marker) for one parameter vector.
  Eigen::VectorXd Displacement(const ArticulatorVector& values) const;
  const Eigen::MatrixXd& matrix() const { return basis_; }

 private:
  Eigen::MatrixXd basis_;  // (3·markers) × kArticulatorCount
};

}  // namespace facecap::sim

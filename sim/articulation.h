#pragma once
// From a time-aligned phone sequence to the actor's true face: articulator trajectories from one
// of two generators, emotion applied to the articulation, and the noise-free marker positions in
// the head frame.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/annotation.h"
#include "core/articulation/cohen_massaro.h"
#include "core/emotion.h"
#include "core/speech/espeak_frontend.h"
#include "core/speech/viseme_map.h"
#include "sim/actor.h"
#include "sim/articulators.h"

namespace facecap::sim {

enum class ArticulationModel { kSecondOrder, kCohenMassaro };
const char* ToString(ArticulationModel model);
bool ParseArticulationModel(const std::string& text, ArticulationModel& model);

// The known Cohen-Massaro parameters of the cohen-massaro generator, one set per articulator
// (targets already include the emotion's gains), so exact-recovery tests have ground truth.
struct CohenMassaroTruth {
  std::vector<core::CohenMassaroParameters> per_articulator;  // kArticulatorCount entries
};

struct ArticulatedTake {
  double rate_hz = 0.0;
  std::int64_t frames = 0;
  std::vector<core::Segment> segments;  // viseme segments in take time (s from frame 0)
  core::LabelTier phones, words;        // in take time
  std::vector<double> stress_times_s;
  Eigen::MatrixXd articulators;         // frames × kArticulatorCount
  Eigen::MatrixXd markers_head;         // frames × 3·markers (all markers, noise-free, head frame mm)
  std::vector<double> mouth_opening_mm; // lip aperture change per frame (for the occlusion model)
  CohenMassaroTruth cohen_massaro;      // filled for the cohen-massaro generator
};

struct ArticulationInput {
  const core::SpokenUtterance* utterance = nullptr;
  core::Emotion emotion = core::Emotion::kNeutral;
  double rate_hz = 60.0;
  double pre_roll_s = 0.5;   // capture starts this long before the speech
  double post_roll_s = 0.5;  // and ends this long after it
  ArticulationModel model = ArticulationModel::kSecondOrder;
  // When set, used instead of EmotionStyle::For(emotion) (the realistic actor passes a style
  // blended by the utterance's intensity, with its posture held elsewhere).
  const EmotionStyle* style = nullptr;
  // The articulation's own clock (the realistic actor): boundary k of the utterance's phones (the
  // start of phone k; k = 0 is the speech onset, k = n its end) is where the sound has it plus
  // gesture_shift_s[k] — negative when the lips move before the sound, as they mostly do. The
  // segments that drive the articulators use these times; the phones (what an aligner finds in
  // the audio) keep the sound's. Empty: both share the sound's clock (the simple actor).
  std::vector<double> gesture_shift_s;
};

// Gesture boundary times: the sound's boundaries `acoustic_s` (ascending) shifted by `shift_s`
// (same size), kept in order with at least `min_gap_s` between neighbours.
std::vector<double> GestureBoundaries(const std::vector<double>& acoustic_s, const std::vector<double>& shift_s,
                                      double min_gap_s = 0.010);

// Throws Error naming the phones the viseme map does not know.
ArticulatedTake Articulate(const ArticulationInput& input, const Actor& actor, const core::VisemeMap& visemes,
                           const FaceShapeBasis& basis);

}  // namespace facecap::sim

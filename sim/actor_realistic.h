#pragma once
// The realistic actor (`simulate --actor realistic`, opt-in; docs/simulator.md). The simple actor
// is linear in 11 articulators and holds each emotion as a constant posture, so its truth FAPs
// have rank ≤ 8 within an emotion and one frame's mean names the emotion. This one drives the
// face through 30 actions (mm, except the blink) — left and right separately, upper and lower lip rounding, lip
// depressors, cheek puff, nostril flare, inner and outer brows, chin raiser, blinks — with
// rounding and spreading that interact non-linearly, per-actor asymmetry and left/right timing
// lag, small independent movements of every action, breathing before speech and swallowing after
// it. Emotion is a process per utterance: an intensity (sometimes weak), sometimes a second
// emotion mixed in, an onset/apex/offset envelope, and a speaking-rate factor.
//
// Everything it draws comes from its own generator streams, so the simple actor's streams (head
// motion, tracker, session plan) are untouched by it.
#include <array>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/emotion.h"
#include "core/marker_layout.h"
#include "sim/aligner_errors.h"
#include "sim/articulators.h"
#include "sim/phone_timing.h"

namespace facecap::sim {

enum Action : int {
  kActJawOpen, kActJawThrust, kActJawShift,
  kActLipSpreadLeft, kActLipSpreadRight,
  kActLipRoundUpper, kActLipRoundLower,
  kActUpperLipRaiseLeft, kActUpperLipRaiseRight,
  kActLowerLipRaise,
  kActLowerLipDepressLeft, kActLowerLipDepressRight,
  kActLipPress,
  kActCornerLiftLeft, kActCornerLiftRight,
  kActBrowInnerLeft, kActBrowInnerRight,
  kActBrowOuterLeft, kActBrowOuterRight,
  kActBrowSqueezeLeft, kActBrowSqueezeRight,
  kActCheekLiftLeft, kActCheekLiftRight,
  kActCheekPuffLeft, kActCheekPuffRight,
  kActNostrilFlareLeft, kActNostrilFlareRight,
  kActNoseWrinkle,
  kActChinRaise,
  kActBlink,  // 0 open … 1 closed; eyelid markers (3.1–3.4) when the layout has them, brows and cheekbones a little
  kActionCount
};
const char* ActionName(int action);

using ActionVector = std::array<double, kActionCount>;

// What differs between two sessions of one actor (the identity — side gains, lag, movement
// amplitudes, posture directions, face size — stays): drawn per session from the session seed when
// the actor seed differs from it (`simulate --actor-seed`; docs/simulator.md, "Sessions of one
// actor"). The session whose seed is the actor seed is that actor's reference session: no variation.
struct SessionVariationOptions {
  double reglue_mm = 2.0;        // every marker re-glued: its neutral position moves uniformly within a ball of this radius
  double energy_spread = 0.10;   // the day's articulation gain × 1 ± this
  double rate_spread = 0.08;     // the day's speaking rate × 1 ± this
  double posture_spread = 0.10;  // each emotion's posture amplitude × 1 ± this (its direction kept)
  double slide_spread = 0.20;    // each skin-slide gain (forehead raise, lower, squeeze; ear) × 1 ± this, kept ≤ 1
  void Check() const;
};

struct RealisticActorOptions {
  double asymmetry_max = 0.30;        // per left/right pair: gains 1 ± a, |a| drawn from [0.08, asymmetry_max]
  double side_lag_max_s = 0.012;      // right side lags (or leads) the left by up to this
  double background_scale = 1.0;      // scales every action's small independent movement
  double weak_probability = 0.25;     // utterances with intensity drawn from [0.2, 0.45] (else [0.55, 1.15])
  double mix_probability = 0.30;      // utterances with a second emotion mixed in (weight 0.2–0.6)
  double rate_spread = 0.15;          // speaking-rate factor drawn from 1 ± rate_spread
  double posture_spread = 0.25;       // this actor's postures: each emotion's action amplitudes × 1 ± this
  double resting_drift_mm = 0.6;      // σ of each action's resting offset, drawn per utterance (the face at rest differs from take to take)
  double blink_rate_hz = 0.3;
  double swallow_probability = 0.35;  // per take, in the post-roll
  double forehead_slide_raise = 0.45; // forehead reference skin moves this fraction of the brow raise (up)
  double forehead_slide_lower = 0.30; // … and of a brow lowering (down)
  double forehead_slide_squeeze = 0.30;  // … and towards the midline with the corrugator (brow squeeze)
  double ear_slide_jaw = 0.03;        // ear references move forward by this fraction of the jaw opening (and half of it down)
  // The articulation's own clock: per utterance the gestures lead the sound by a time drawn from
  // [gesture_lead_min_s, gesture_lead_max_s], and every phone boundary moves by a further normal
  // error of σ gesture_jitter_s (clipped at 3 σ), so the phones an aligner finds in the audio and
  // the movements they label do not share one clock.
  double gesture_lead_min_s = 0.010, gesture_lead_max_s = 0.060;
  double gesture_jitter_s = 0.015;
  // The sound's own phone durations (sim/phone_timing.h): drawn per utterance from espeak-ng's,
  // the audio time-stretched to them; the rate factor above is one factor of the model.
  PhoneTimingOptions timing;
  // The realistic session's forced aligner: a real one's mistakes besides its jitter.
  AlignerErrorOptions aligner;
  SessionVariationOptions session;  // between sessions of one actor
  void Check() const;
};

// One session's departures from the actor as drawn (truth/session.json → session_variation).
struct SessionVariation {
  bool reference_session = true;                 // the actor's own seed: everything below is neutral
  std::vector<Eigen::Vector3d> marker_shift_mm;  // per layout marker, head frame (empty: none)
  double energy = 1.0, rate = 1.0;
  std::array<double, 7> posture_scale{1, 1, 1, 1, 1, 1, 1};  // per core::Emotion
  double forehead_raise_scale = 1.0, forehead_lower_scale = 1.0, forehead_squeeze_scale = 1.0, ear_scale = 1.0;
};
// This actor, drawn once per session: asymmetry, timing lag, postures, movement amplitudes.
struct RealisticActor {
  RealisticActorOptions options;
  ActionVector side_gain{};           // per action (left ones 1 + a, right ones 1 − a, others 1)
  double right_lag_s = 0.0;
  ActionVector background_mm{};       // σ of each action's independent movement
  std::array<ActionVector, 7> posture{};  // per core::Emotion, mm at intensity 1 (side gains applied)
  SessionVariation session;           // this session's departures (energy and rate apply per utterance)
};
RealisticActor MakeRealisticActor(const RealisticActorOptions& options, std::mt19937_64& rng);

SessionVariation DrawSessionVariation(const SessionVariationOptions& options, int markers, std::mt19937_64& rng);
// Scales the actor's postures and slide gains, sets its session energy and rate, and moves the
// layout's neutral positions (the actor's layout, whose FAPU stay the identity's: the face is the same).
void ApplySessionVariation(const SessionVariation& variation, RealisticActor& actor, core::MarkerLayout& layout);

// One utterance's emotion as a process. Times are take time (s from frame 0).
struct UtteranceEmotion {
  core::Emotion primary = core::Emotion::kNeutral;
  double intensity = 0.0;             // 0 for neutral
  std::optional<core::Emotion> secondary;
  double secondary_weight = 0.0;
  double onset_s = 0.0, onset_duration_s = 0.5;    // rise from 0 to the apex
  double offset_s = 0.0, offset_duration_s = 0.8;  // decay from the apex to end_level
  double end_level = 0.5;             // drawn from [0.2, 0.6]
  double rate_factor = 1.0;           // speaking rate × this
  double articulation_factor = 1.0;   // oral articulation gain × this
};

// Per phone boundary (n phones: n + 1 boundaries), how far the gestures are from the sound (s).
std::vector<double> DrawGestureShifts(std::size_t boundaries, const RealisticActorOptions& options, std::mt19937_64& rng);

// Draws the utterance's emotion; speech times are filled in later by PlaceEnvelope.
UtteranceEmotion DrawUtteranceEmotion(core::Emotion emotion, const RealisticActorOptions& options, std::mt19937_64& rng);
// Places onset and offset relative to the speech (take time of its first and last phone).
void PlaceEnvelope(double speech_start_s, double speech_end_s, UtteranceEmotion& emotion, std::mt19937_64& rng);

// The style the oral articulation generator uses for this utterance: gains, tempo, stress brows
// and speaking rate blended between neutral and the emotion(s) by intensity; no held posture (the
// posture is applied as actions, on the utterance's envelope).
EmotionStyle BlendedStyle(const UtteranceEmotion& emotion);

// Envelope value 0 … 1 of the primary emotion at take time t (the secondary uses the same shape).
double EmotionEnvelope(const UtteranceEmotion& emotion, double t);

// What the realistic face did during one take (written to truth/<take>/, docs/session-layout.md).
struct RealisticTruth {
  bool present = false;
  UtteranceEmotion emotion;
  Eigen::MatrixXd actions;                 // frames × kActionCount
  Eigen::VectorXd emotion_weight, mix_weight;  // per frame: intensity × envelope of primary, secondary
  Eigen::MatrixXd reference_slide;         // frames × 3·references: head-frame skin slide (mm)
  std::vector<int> reference_markers;      // layout indices of those columns
  ActionVector resting_offset{};           // this utterance's resting-face offset per action (mm)
  std::vector<double> blink_times_s;       // blink centres
  double swallow_s = -1.0;                 // swallow centre, −1 when none
  double breath_amplitude = 0.0;
  PhoneTiming timing;                      // espeak's and the drawn phone durations (phone_timing.csv)
};

// Marker displacement (head frame, mm) per unit of each action, by MPEG-4 feature point;
// left/right pairs mirror in x. Reference markers and markers without a feature point are zero.
class ActionBasis {
 public:
  explicit ActionBasis(const core::MarkerLayout& layout);
  const Eigen::MatrixXd& matrix() const { return basis_; }  // (3·markers) × kActionCount

 private:
  Eigen::MatrixXd basis_;
};

}  // namespace facecap::sim

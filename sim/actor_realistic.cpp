#include "sim/actor_realistic.h"

#include <algorithm>
#include <cmath>

#include "core/options.h"

namespace facecap::sim {
namespace {

// Left action → its right twin (−1: the action has no side).
int RightTwin(int action) {
  switch (action) {
    case kActLipSpreadLeft: return kActLipSpreadRight;
    case kActUpperLipRaiseLeft: return kActUpperLipRaiseRight;
    case kActLowerLipDepressLeft: return kActLowerLipDepressRight;
    case kActCornerLiftLeft: return kActCornerLiftRight;
    case kActBrowInnerLeft: return kActBrowInnerRight;
    case kActBrowOuterLeft: return kActBrowOuterRight;
    case kActBrowSqueezeLeft: return kActBrowSqueezeRight;
    case kActCheekLiftLeft: return kActCheekLiftRight;
    case kActCheekPuffLeft: return kActCheekPuffRight;
    case kActNostrilFlareLeft: return kActNostrilFlareRight;
    default: return -1;
  }
}

double Smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// Postures at intensity 1 (mm), for the face's left side; Both() mirrors onto the right. Values
// follow the FACS action units of each emotion's prototype (happy AU6+12, sad AU1+4+15+17,
// surprised AU1+2+26, disgusted AU9+10+4, afraid AU1+2+4+20+26, angry AU4+7+23+24), not measurements.
struct PostureEntry {
  int action;
  double mm;
};
std::vector<PostureEntry> PrototypePosture(core::Emotion emotion) {
  switch (emotion) {
    case core::Emotion::kNeutral: return {};
    case core::Emotion::kHappy:
      return {{kActLipSpreadLeft, 3.5}, {kActCornerLiftLeft, 4.0}, {kActCheekLiftLeft, 3.0},
              {kActLowerLipDepressLeft, 0.8}, {kActBrowOuterLeft, -0.5}, {kActJawOpen, 1.0}};
    case core::Emotion::kSad:
      return {{kActCornerLiftLeft, -2.0}, {kActBrowInnerLeft, 3.0}, {kActBrowSqueezeLeft, 1.5},
              {kActLipSpreadLeft, -1.0}, {kActChinRaise, 1.5}, {kActBrowOuterLeft, -0.8}};
    case core::Emotion::kSurprised:
      return {{kActBrowInnerLeft, 6.0}, {kActBrowOuterLeft, 5.5}, {kActJawOpen, 3.0},
              {kActUpperLipRaiseLeft, 0.5}, {kActLipRoundLower, 0.5}};
    case core::Emotion::kDisgusted:
      return {{kActUpperLipRaiseLeft, 2.5}, {kActNoseWrinkle, 2.0}, {kActBrowSqueezeLeft, 2.0},
              {kActBrowInnerLeft, -1.5}, {kActBrowOuterLeft, -1.0}, {kActCornerLiftLeft, -1.0},
              {kActNostrilFlareLeft, 1.0}, {kActChinRaise, 1.5}, {kActLowerLipDepressLeft, 1.0}};
    case core::Emotion::kAfraid:
      return {{kActBrowInnerLeft, 5.0}, {kActBrowOuterLeft, 2.5}, {kActBrowSqueezeLeft, 2.0},
              {kActLipSpreadLeft, 2.5}, {kActJawOpen, 1.0}, {kActLowerLipDepressLeft, 1.5}};
    case core::Emotion::kAngry:
      return {{kActBrowInnerLeft, -3.5}, {kActBrowOuterLeft, -1.5}, {kActBrowSqueezeLeft, 3.0},
              {kActLipPress, 1.0}, {kActNostrilFlareLeft, 1.5}, {kActUpperLipRaiseLeft, 0.8},
              {kActChinRaise, 1.0}, {kActJawThrust, 0.5}};
  }
  return {};
}

// σ of each action's small independent movement (mm) before the actor's own ±30 %.
double BackgroundMm(int action) {
  switch (action) {
    case kActJawOpen: case kActLipSpreadLeft: case kActLipSpreadRight: case kActLipRoundUpper:
    case kActLipRoundLower: return 0.30;
    case kActCornerLiftLeft: case kActCornerLiftRight: case kActBrowInnerLeft: case kActBrowInnerRight:
    case kActBrowOuterLeft: case kActBrowOuterRight: return 0.35;
    case kActNostrilFlareLeft: case kActNostrilFlareRight: case kActNoseWrinkle: return 0.15;
    case kActBlink: return 0.0;
    default: return 0.22;
  }
}

// Feature-point displacement per unit action (head frame, mm; +x the face's left). Entries of a
// left action are mirrored (feature point and x) onto its right twin.
struct BasisEntry {
  const char* feature_point;
  int action;
  double x, y, z;
};
constexpr BasisEntry kActionBasis[] = {
    {"2.1", kActJawOpen, 0, -1.0, -0.30}, {"2.10", kActJawOpen, 0, -0.9, -0.25}, {"8.2", kActJawOpen, 0, -0.85, -0.15},
    {"8.7", kActJawOpen, 0, -0.75, -0.12}, {"8.8", kActJawOpen, 0, -0.75, -0.12}, {"8.3", kActJawOpen, 0, -0.40, -0.10},
    {"8.4", kActJawOpen, 0, -0.40, -0.10}, {"2.13", kActJawOpen, 0, -0.45, -0.15}, {"2.14", kActJawOpen, 0, -0.45, -0.15},
    {"5.1", kActJawOpen, 0, -0.15, 0}, {"5.2", kActJawOpen, 0, -0.15, 0},
    {"2.1", kActJawThrust, 0, 0, 1.0}, {"2.10", kActJawThrust, 0, 0, 1.0}, {"8.2", kActJawThrust, 0, 0, 0.8},
    {"8.7", kActJawThrust, 0, 0, 0.7}, {"8.8", kActJawThrust, 0, 0, 0.7}, {"2.13", kActJawThrust, 0, 0, 1.0},
    {"2.14", kActJawThrust, 0, 0, 1.0},
    {"2.1", kActJawShift, 1.0, 0, 0}, {"2.10", kActJawShift, 1.0, 0, 0}, {"8.2", kActJawShift, 0.8, 0, 0},
    {"8.7", kActJawShift, 0.7, 0, 0}, {"8.8", kActJawShift, 0.7, 0, 0}, {"2.13", kActJawShift, 1.0, 0, 0},
    {"2.14", kActJawShift, 1.0, 0, 0},
    {"8.3", kActLipSpreadLeft, 1.0, 0, -0.25}, {"8.5", kActLipSpreadLeft, 0.5, 0, -0.1}, {"8.7", kActLipSpreadLeft, 0.5, 0, -0.1},
    {"8.1", kActLipRoundUpper, 0, -0.1, 1.0}, {"8.5", kActLipRoundUpper, -0.4, 0, 0.8}, {"8.6", kActLipRoundUpper, 0.4, 0, 0.8},
    {"8.3", kActLipRoundUpper, -0.4, 0, 0.15}, {"8.4", kActLipRoundUpper, 0.4, 0, 0.15},
    {"8.2", kActLipRoundLower, 0, 0.2, 1.0}, {"8.7", kActLipRoundLower, -0.4, 0, 0.8}, {"8.8", kActLipRoundLower, 0.4, 0, 0.8},
    {"8.3", kActLipRoundLower, -0.4, 0, 0.15}, {"8.4", kActLipRoundLower, 0.4, 0, 0.15},
    {"8.5", kActUpperLipRaiseLeft, 0, 0.8, 0.05}, {"8.1", kActUpperLipRaiseLeft, 0, 0.5, 0.05}, {"8.3", kActUpperLipRaiseLeft, 0, 0.2, 0},
    {"8.2", kActLowerLipRaise, 0, 1.0, -0.4}, {"8.7", kActLowerLipRaise, 0, 0.8, -0.3}, {"8.8", kActLowerLipRaise, 0, 0.8, -0.3},
    {"8.7", kActLowerLipDepressLeft, 0.1, -1.0, 0.1}, {"8.2", kActLowerLipDepressLeft, 0, -0.4, 0.05},
    {"8.3", kActLowerLipDepressLeft, 0, -0.2, 0},
    {"8.1", kActLipPress, 0, -0.5, 0.1}, {"8.2", kActLipPress, 0, 0.6, 0.1}, {"8.5", kActLipPress, 0, -0.4, 0},
    {"8.6", kActLipPress, 0, -0.4, 0}, {"8.7", kActLipPress, 0, 0.5, 0}, {"8.8", kActLipPress, 0, 0.5, 0},
    {"8.3", kActCornerLiftLeft, 0.3, 1.0, -0.2}, {"5.3", kActCornerLiftLeft, 0.1, 0.5, 0.1}, {"5.1", kActCornerLiftLeft, 0.1, 0.3, 0.1},
    {"4.1", kActBrowInnerLeft, 0, 1.0, 0}, {"4.3", kActBrowInnerLeft, 0, 0.5, 0.03},
    {"4.5", kActBrowOuterLeft, 0, 1.0, 0}, {"4.3", kActBrowOuterLeft, 0, 0.6, 0.03},
    {"4.1", kActBrowSqueezeLeft, -1.0, -0.3, 0.1}, {"4.3", kActBrowSqueezeLeft, -0.5, -0.2, 0},
    {"5.1", kActCheekLiftLeft, 0.1, 0.6, 0.2}, {"5.3", kActCheekLiftLeft, 0, 1.0, 0.2},
    {"5.1", kActCheekPuffLeft, 1.0, 0, 0.6}, {"5.3", kActCheekPuffLeft, 0.2, 0, 0.2}, {"8.3", kActCheekPuffLeft, 0.15, 0, 0.1},
    {"9.1", kActNostrilFlareLeft, 1.0, 0.1, 0},
    {"9.1", kActNoseWrinkle, 0, 1.0, 0}, {"9.2", kActNoseWrinkle, 0, 1.0, 0}, {"9.3", kActNoseWrinkle, 0, 0.3, 0},
    {"8.1", kActNoseWrinkle, 0, 0.3, 0}, {"4.1", kActNoseWrinkle, 0, -0.2, 0}, {"4.2", kActNoseWrinkle, 0, -0.2, 0},
    {"2.10", kActChinRaise, 0, 1.0, 0.3}, {"8.2", kActChinRaise, 0, 0.4, 0.4}, {"8.7", kActChinRaise, 0, 0.3, 0.3},
    {"8.8", kActChinRaise, 0, 0.3, 0.3},
    // Blink: the upper lid closes ~9 mm, the lower rises ~1.5 mm; orbicularis oculi pulls the
    // outer brows down and the cheekbones up a little (what a layout without eyelid markers sees).
    {"3.1", kActBlink, 0, -9.0, 0.5}, {"3.2", kActBlink, 0, -9.0, 0.5}, {"3.3", kActBlink, 0, 1.5, 0},
    {"3.4", kActBlink, 0, 1.5, 0}, {"4.5", kActBlink, 0, -0.4, 0}, {"4.6", kActBlink, 0, -0.4, 0},
    {"5.3", kActBlink, 0, 0.3, 0}, {"5.4", kActBlink, 0, 0.3, 0},
};

std::string MirrorFeaturePoint(const std::string& point) {
  // MPEG-4: in groups 2–5, 8, 9 odd minor numbers are on the left, their right twin is the next one.
  static const char* pairs[][2] = {{"8.3", "8.4"}, {"8.5", "8.6"}, {"8.7", "8.8"}, {"4.1", "4.2"}, {"4.3", "4.4"},
                                   {"4.5", "4.6"}, {"5.1", "5.2"}, {"5.3", "5.4"}, {"9.1", "9.2"}, {"3.1", "3.2"},
                                   {"3.3", "3.4"}, {"2.13", "2.14"}};
  for (const auto& pair : pairs) {
    if (point == pair[0]) return pair[1];
    if (point == pair[1]) return pair[0];
  }
  return point;
}

}  // namespace

const char* ActionName(int action) {
  static const char* names[kActionCount] = {
      "jaw_open", "jaw_thrust", "jaw_shift", "lip_spread_left", "lip_spread_right", "lip_round_upper",
      "lip_round_lower", "upper_lip_raise_left", "upper_lip_raise_right", "lower_lip_raise",
      "lower_lip_depress_left", "lower_lip_depress_right", "lip_press", "corner_lift_left", "corner_lift_right",
      "brow_inner_left", "brow_inner_right", "brow_outer_left", "brow_outer_right", "brow_squeeze_left",
      "brow_squeeze_right", "cheek_lift_left", "cheek_lift_right", "cheek_puff_left", "cheek_puff_right",
      "nostril_flare_left", "nostril_flare_right", "nose_wrinkle", "chin_raise", "blink"};
  return action >= 0 && action < kActionCount ? names[action] : "?";
}

void RealisticActorOptions::Check() const {
  auto in = [](double value, double lo, double hi) { return std::isfinite(value) && value >= lo && value <= hi; };
  CheckOption(in(asymmetry_max, 0.08, 0.6), "realistic actor", "asymmetry_max", asymmetry_max, "must be in [0.08, 0.6]");
  CheckOption(in(side_lag_max_s, 0, 0.05), "realistic actor", "side_lag_max_s", side_lag_max_s, "must be in [0, 0.05]");
  CheckOption(in(background_scale, 0, 5), "realistic actor", "background_scale", background_scale, "must be in [0, 5]");
  CheckOption(in(weak_probability, 0, 1), "realistic actor", "weak_probability", weak_probability, "must be in [0, 1]");
  CheckOption(in(mix_probability, 0, 1), "realistic actor", "mix_probability", mix_probability, "must be in [0, 1]");
  CheckOption(in(rate_spread, 0, 0.5), "realistic actor", "rate_spread", rate_spread, "must be in [0, 0.5]");
  CheckOption(in(posture_spread, 0, 0.9), "realistic actor", "posture_spread", posture_spread, "must be in [0, 0.9]");
  CheckOption(in(resting_drift_mm, 0, 3), "realistic actor", "resting_drift_mm", resting_drift_mm, "must be in [0, 3]");
  CheckOption(in(blink_rate_hz, 0, 2), "realistic actor", "blink_rate_hz", blink_rate_hz, "must be in [0, 2]");
  CheckOption(in(swallow_probability, 0, 1), "realistic actor", "swallow_probability", swallow_probability,
              "must be in [0, 1]");
  for (double fraction : {forehead_slide_raise, forehead_slide_lower, forehead_slide_squeeze, ear_slide_jaw})
    CheckOption(in(fraction, 0, 1), "realistic actor", "forehead_slide_* / ear_slide_jaw", fraction, "must be in [0, 1]");
  CheckOption(in(gesture_lead_min_s, -0.1, 0.2), "realistic actor", "gesture_lead_min_s", gesture_lead_min_s,
              "must be in [-0.1, 0.2]");
  CheckOption(in(gesture_lead_max_s, gesture_lead_min_s, 0.2), "realistic actor", "gesture_lead_max_s",
              gesture_lead_max_s, "must be in [gesture_lead_min_s, 0.2]");
  CheckOption(in(gesture_jitter_s, 0, 0.05), "realistic actor", "gesture_jitter_s", gesture_jitter_s, "must be in [0, 0.05]");
  timing.Check();
  aligner.Check();
  session.Check();
}

void SessionVariationOptions::Check() const {
  auto in = [](double value, double lo, double hi) { return std::isfinite(value) && value >= lo && value <= hi; };
  CheckOption(in(reglue_mm, 0, 10), "session variation", "reglue_mm", reglue_mm, "must be in [0, 10]");
  CheckOption(in(energy_spread, 0, 0.5), "session variation", "energy_spread", energy_spread, "must be in [0, 0.5]");
  CheckOption(in(rate_spread, 0, 0.5), "session variation", "rate_spread", rate_spread, "must be in [0, 0.5]");
  CheckOption(in(posture_spread, 0, 0.5), "session variation", "posture_spread", posture_spread, "must be in [0, 0.5]");
  CheckOption(in(slide_spread, 0, 0.9), "session variation", "slide_spread", slide_spread, "must be in [0, 0.9]");
}

SessionVariation DrawSessionVariation(const SessionVariationOptions& options, int markers, std::mt19937_64& rng) {
  options.Check();
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  SessionVariation variation;
  variation.reference_session = false;
  for (int m = 0; m < markers; ++m) {
    Eigen::Vector3d offset;  // uniform in the unit ball, as the first gluing (sim/actor.cpp)
    do offset = Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    while (offset.squaredNorm() > 1.0);
    variation.marker_shift_mm.push_back(options.reglue_mm * offset);
  }
  variation.energy = 1.0 + options.energy_spread * unit(rng);
  variation.rate = 1.0 + options.rate_spread * unit(rng);
  for (double& scale : variation.posture_scale) scale = 1.0 + options.posture_spread * unit(rng);
  for (double* scale : {&variation.forehead_raise_scale, &variation.forehead_lower_scale,
                        &variation.forehead_squeeze_scale, &variation.ear_scale})
    *scale = 1.0 + options.slide_spread * unit(rng);
  return variation;
}

void ApplySessionVariation(const SessionVariation& variation, RealisticActor& actor, core::MarkerLayout& layout) {
  if (variation.reference_session) return;
  for (std::size_t e = 0; e < actor.posture.size(); ++e)
    for (double& mm : actor.posture[e]) mm *= variation.posture_scale[e];
  RealisticActorOptions& o = actor.options;
  o.forehead_slide_raise = std::min(1.0, o.forehead_slide_raise * variation.forehead_raise_scale);
  o.forehead_slide_lower = std::min(1.0, o.forehead_slide_lower * variation.forehead_lower_scale);
  o.forehead_slide_squeeze = std::min(1.0, o.forehead_slide_squeeze * variation.forehead_squeeze_scale);
  o.ear_slide_jaw = std::min(1.0, o.ear_slide_jaw * variation.ear_scale);
  actor.session = variation;
  for (std::size_t m = 0; m < layout.markers.size() && m < variation.marker_shift_mm.size(); ++m)
    if (layout.markers[m].neutral_mm) *layout.markers[m].neutral_mm += variation.marker_shift_mm[m];
}

std::vector<double> DrawGestureShifts(std::size_t boundaries, const RealisticActorOptions& options, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> lead(options.gesture_lead_min_s, options.gesture_lead_max_s);
  std::normal_distribution<double> jitter(0.0, 1.0);
  const double utterance_lead = lead(rng);
  std::vector<double> shifts(boundaries);
  for (double& shift : shifts) shift = -utterance_lead + options.gesture_jitter_s * std::clamp(jitter(rng), -3.0, 3.0);
  return shifts;
}

RealisticActor MakeRealisticActor(const RealisticActorOptions& options, std::mt19937_64& rng) {
  options.Check();
  std::uniform_real_distribution<double> unit(-1.0, 1.0), uniform01(0.0, 1.0);
  RealisticActor actor;
  actor.options = options;
  actor.side_gain.fill(1.0);
  for (int left = 0; left < kActionCount; ++left) {
    const int right = RightTwin(left);
    if (right < 0) continue;
    const double sign = uniform01(rng) < 0.5 ? -1.0 : 1.0;
    const double a = sign * (0.08 + (options.asymmetry_max - 0.08) * uniform01(rng));
    actor.side_gain[left] = 1.0 + a;
    actor.side_gain[right] = 1.0 - a;
  }
  actor.right_lag_s = options.side_lag_max_s * unit(rng);
  for (int a = 0; a < kActionCount; ++a)
    actor.background_mm[a] = options.background_scale * BackgroundMm(a) * (1.0 + 0.3 * unit(rng));
  for (core::Emotion emotion : core::kAllEmotions) {
    ActionVector& posture = actor.posture[static_cast<std::size_t>(emotion)];
    posture.fill(0.0);
    for (const auto& entry : PrototypePosture(emotion)) {
      // This actor's version of the prototype: each component scaled, left and right separately.
      posture[entry.action] += entry.mm * (1.0 + options.posture_spread * unit(rng));
      if (const int right = RightTwin(entry.action); right >= 0)
        posture[right] += entry.mm * (1.0 + options.posture_spread * unit(rng));
    }
    if (emotion == core::Emotion::kNeutral) continue;
    // Idiosyncrasies: a few actions the prototype leaves alone, this actor moves a little.
    for (int a = 0; a < kActBlink; ++a)
      if (posture[a] == 0.0 && uniform01(rng) < 0.3) posture[a] = 0.8 * unit(rng);
    for (int a = 0; a < kActionCount; ++a) posture[a] *= actor.side_gain[a];
  }
  return actor;
}

UtteranceEmotion DrawUtteranceEmotion(core::Emotion emotion, const RealisticActorOptions& options,
                                      std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uniform01(0.0, 1.0);
  UtteranceEmotion e;
  e.primary = emotion;
  const bool weak = uniform01(rng) < options.weak_probability;
  const double strength = weak ? 0.2 + 0.25 * uniform01(rng) : 0.55 + 0.6 * uniform01(rng);
  e.intensity = emotion == core::Emotion::kNeutral ? 0.0 : strength;
  if (uniform01(rng) < options.mix_probability) {
    // A second emotion, never neutral and never the primary one.
    std::vector<core::Emotion> others;
    for (core::Emotion other : core::kAllEmotions)
      if (other != emotion && other != core::Emotion::kNeutral) others.push_back(other);
    e.secondary = others[std::min(others.size() - 1, static_cast<std::size_t>(uniform01(rng) * others.size()))];
    e.secondary_weight = 0.2 + 0.4 * uniform01(rng);
  }
  e.rate_factor = 1.0 + options.rate_spread * (2 * uniform01(rng) - 1);
  e.articulation_factor = 0.85 + 0.3 * uniform01(rng);
  return e;
}

void PlaceEnvelope(double speech_start_s, double speech_end_s, UtteranceEmotion& emotion, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uniform01(0.0, 1.0);
  emotion.onset_s = std::max(0.0, speech_start_s - 0.45 + 0.8 * uniform01(rng));
  emotion.onset_duration_s = 0.3 + 0.6 * uniform01(rng);
  emotion.offset_s = std::max(emotion.onset_s + emotion.onset_duration_s, speech_end_s - 0.8 + 0.6 * uniform01(rng));
  emotion.offset_duration_s = 0.4 + 0.6 * uniform01(rng);
  emotion.end_level = 0.2 + 0.4 * uniform01(rng);
}

double EmotionEnvelope(const UtteranceEmotion& emotion, double t) {
  const double rise = Smoothstep((t - emotion.onset_s) / emotion.onset_duration_s);
  const double fall = Smoothstep((t - emotion.offset_s) / emotion.offset_duration_s);
  return rise * (1.0 - (1.0 - emotion.end_level) * fall);
}

EmotionStyle BlendedStyle(const UtteranceEmotion& emotion) {
  const EmotionStyle neutral = EmotionStyle::For(core::Emotion::kNeutral);
  const EmotionStyle primary = EmotionStyle::For(emotion.primary);
  const EmotionStyle secondary = EmotionStyle::For(emotion.secondary.value_or(core::Emotion::kNeutral));
  const double i = emotion.intensity, w = emotion.secondary ? emotion.secondary_weight : 0.0;
  auto blend = [&](double EmotionStyle::*field) {
    return neutral.*field + i * (primary.*field - neutral.*field) + w * (secondary.*field - neutral.*field);
  };
  EmotionStyle style;  // offset stays zero: the posture is applied as actions on the envelope
  style.articulation_gain = blend(&EmotionStyle::articulation_gain) * emotion.articulation_factor;
  style.jaw_gain = blend(&EmotionStyle::jaw_gain);
  style.time_constant_scale = std::max(0.5, blend(&EmotionStyle::time_constant_scale));
  style.stress_brow_mm = blend(&EmotionStyle::stress_brow_mm);
  style.words_per_minute = blend(&EmotionStyle::words_per_minute) * emotion.rate_factor;
  style.pitch = std::clamp(blend(&EmotionStyle::pitch), 0.0, 100.0);
  style.pitch_range = std::clamp(blend(&EmotionStyle::pitch_range), 0.0, 100.0);
  return style;
}

ActionBasis::ActionBasis(const core::MarkerLayout& layout) : basis_(Eigen::MatrixXd::Zero(3 * layout.size(), kActionCount)) {
  auto add = [&](const std::string& point, int action, const Eigen::Vector3d& d) {
    const int marker = layout.FindFeaturePoint(point);
    if (marker < 0 || layout.markers[static_cast<std::size_t>(marker)].role != core::MarkerRole::kFacial) return;
    basis_.block<3, 1>(3 * marker, action) += d;
  };
  for (const auto& entry : kActionBasis) {
    add(entry.feature_point, entry.action, {entry.x, entry.y, entry.z});
    if (const int right = RightTwin(entry.action); right >= 0)
      add(MirrorFeaturePoint(entry.feature_point), right, {-entry.x, entry.y, entry.z});
  }
}

}  // namespace facecap::sim

#include "sim/realistic_face.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/skin_slide.h"

namespace facecap::sim {
namespace {

// Smooth random movement with unit standard deviation over the take: white noise through two
// one-pole low-passes of time constant tau (a second-order, band-limited wander).
Eigen::VectorXd SmoothNoise(Eigen::Index frames, double rate_hz, double tau_s, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const double alpha = 1.0 - std::exp(-1.0 / (tau_s * rate_hz));
  Eigen::VectorXd out(frames);
  double a = normal(rng), b = a;
  for (Eigen::Index f = 0; f < frames; ++f) {
    a += alpha * (normal(rng) - a);
    b += alpha * (a - b);
    out[f] = b;
  }
  out.array() -= out.mean();
  const double sd = std::sqrt(out.squaredNorm() / std::max<double>(1.0, static_cast<double>(frames)));
  return sd > 1e-12 ? Eigen::VectorXd(out / sd) : Eigen::VectorXd(Eigen::VectorXd::Zero(frames));
}

// Column `a` of `values` at time t − lag (linear interpolation, held at the ends).
double Delayed(const Eigen::MatrixXd& values, int a, double frame_position) {
  const Eigen::Index last = values.rows() - 1;
  if (frame_position <= 0) return values(0, a);
  if (frame_position >= static_cast<double>(last)) return values(last, a);
  const auto f = static_cast<Eigen::Index>(frame_position);
  const double w = frame_position - static_cast<double>(f);
  return (1 - w) * values(f, a) + w * values(f + 1, a);
}

double Gaussian(double t, double centre, double sigma) { return std::exp(-0.5 * std::pow((t - centre) / sigma, 2)); }

// Rounding suppresses spreading (the orbicularis oris and risorius oppose each other), and a wide
// jaw opening flattens the protrusion: the oral actions are not a linear function of the drive.
double EffectiveSpread(double spread, double round) { return spread > 0 ? spread * std::exp(-std::max(round, 0.0) / 2.5) : spread; }
double EffectiveRound(double round, double spread, double jaw) {
  return round * std::exp(-std::max(spread, 0.0) / 4.0) / (1.0 + std::max(jaw, 0.0) / 12.0);
}

}  // namespace

void ApplyRealisticFace(const RealisticActor& realistic, const Actor& actor, const ActionBasis& basis,
                        ArticulatedTake& take, RealisticTruth& truth, std::mt19937_64& rng) {
  const RealisticActorOptions& options = realistic.options;
  const Eigen::Index frames = take.frames;
  const double rate = take.rate_hz;
  std::uniform_real_distribution<double> uniform01(0.0, 1.0);

  double speech_start = 0.0, speech_end = frames / rate;
  for (const auto& phone : take.phones.intervals)
    if (phone.label != "_") {
      speech_start = phone.start_s;
      break;
    }
  for (auto it = take.phones.intervals.rbegin(); it != take.phones.intervals.rend(); ++it)
    if (it->label != "_") {
      speech_end = it->end_s;
      break;
    }
  truth.present = true;
  PlaceEnvelope(speech_start, speech_end, truth.emotion, rng);
  const UtteranceEmotion& emotion = truth.emotion;

  // Random processes, drawn in a fixed order.
  const Eigen::VectorXd lip_gain = 1.0 + 0.12 * SmoothNoise(frames, rate, 0.6, rng).array();
  const Eigen::VectorXd jaw_gain = 1.0 + 0.12 * SmoothNoise(frames, rate, 0.6, rng).array();
  const Eigen::VectorXd apex = 1.0 + 0.12 * SmoothNoise(frames, rate, 0.5, rng).array();
  Eigen::MatrixXd background(frames, kActionCount);
  for (int a = 0; a < kActionCount; ++a)
    background.col(a) = realistic.background_mm[a] * SmoothNoise(frames, rate, 0.25 + 0.35 * uniform01(rng), rng);
  std::normal_distribution<double> normal(0.0, 1.0);
  truth.resting_offset.fill(0.0);
  for (int a = 0; a < kActBlink; ++a) truth.resting_offset[a] = options.resting_drift_mm * normal(rng);
  truth.breath_amplitude = 0.4 + 0.8 * uniform01(rng);
  truth.swallow_s = -1.0;
  const double post_roll = frames / rate - speech_end;
  if (uniform01(rng) < options.swallow_probability && post_roll >= 0.4)
    truth.swallow_s = speech_end + 0.2 + (post_roll - 0.4) * uniform01(rng);
  truth.blink_times_s.clear();
  if (options.blink_rate_hz > 0) {
    std::exponential_distribution<double> gap(options.blink_rate_hz);
    for (double t = gap(rng); t < frames / rate; t += 0.3 + gap(rng)) truth.blink_times_s.push_back(t);
  }

  const Eigen::MatrixXd& drive = take.articulators;  // the oral generator's output, no posture
  const ActionVector& gain = realistic.side_gain;
  const ActionVector& primary = realistic.posture[static_cast<std::size_t>(emotion.primary)];
  const ActionVector& secondary = realistic.posture[static_cast<std::size_t>(emotion.secondary.value_or(core::Emotion::kNeutral))];
  truth.actions.resize(frames, kActionCount);
  truth.emotion_weight.resize(frames);
  truth.mix_weight.resize(frames);
  double lower_round = drive(0, kLipRound);  // the lower lip follows rounding a little later
  const double lower_alpha = 1.0 - std::exp(-1.0 / (0.03 * rate));
  for (Eigen::Index f = 0; f < frames; ++f) {
    const double t = f / rate;
    const double right_position = static_cast<double>(f) - realistic.right_lag_s * rate;
    auto left = [&](int a) { return drive(f, a); };
    auto right = [&](int a) { return Delayed(drive, a, right_position); };
    const double g = lip_gain[f];
    const double jaw = drive(f, kJawOpen) * jaw_gain[f];
    lower_round += lower_alpha * (drive(f, kLipRound) - lower_round);
    ActionVector act{};
    act[kActJawOpen] = jaw;
    act[kActJawThrust] = 0.1 * g * left(kLipRound);
    act[kActLipSpreadLeft] = gain[kActLipSpreadLeft] * g * EffectiveSpread(left(kLipSpread), left(kLipRound));
    act[kActLipSpreadRight] = gain[kActLipSpreadRight] * g * EffectiveSpread(right(kLipSpread), right(kLipRound));
    act[kActLipRoundUpper] = g * EffectiveRound(left(kLipRound), left(kLipSpread), jaw);
    act[kActLipRoundLower] = g * EffectiveRound(lower_round, left(kLipSpread), jaw);
    act[kActUpperLipRaiseLeft] = gain[kActUpperLipRaiseLeft] * g * left(kUpperLipRaise);
    act[kActUpperLipRaiseRight] = gain[kActUpperLipRaiseRight] * g * right(kUpperLipRaise);
    act[kActLowerLipRaise] = g * left(kLowerLipRaise);
    act[kActLipPress] = g * left(kLipPress);
    act[kActCheekPuffLeft] = 0.25 * gain[kActCheekPuffLeft] * left(kLipPress);  // pressure behind closed lips
    act[kActCheekPuffRight] = 0.25 * gain[kActCheekPuffRight] * right(kLipPress);
    act[kActChinRaise] = 0.3 * left(kLipPress);
    act[kActCornerLiftLeft] = gain[kActCornerLiftLeft] * left(kCornerLift);
    act[kActCornerLiftRight] = gain[kActCornerLiftRight] * right(kCornerLift);
    act[kActBrowInnerLeft] = 0.8 * gain[kActBrowInnerLeft] * left(kBrowRaise);  // stress-linked brow raises
    act[kActBrowInnerRight] = 0.8 * gain[kActBrowInnerRight] * right(kBrowRaise);
    act[kActBrowOuterLeft] = gain[kActBrowOuterLeft] * left(kBrowRaise);
    act[kActBrowOuterRight] = gain[kActBrowOuterRight] * right(kBrowRaise);
    act[kActBrowSqueezeLeft] = gain[kActBrowSqueezeLeft] * left(kBrowSqueeze);
    act[kActBrowSqueezeRight] = gain[kActBrowSqueezeRight] * right(kBrowSqueeze);
    act[kActCheekLiftLeft] = gain[kActCheekLiftLeft] * left(kCheekLift);
    act[kActCheekLiftRight] = gain[kActCheekLiftRight] * right(kCheekLift);
    act[kActNoseWrinkle] = left(kNoseWrinkle);

    // Emotion on its envelope, the apex wandering ±12 %.
    const double envelope = EmotionEnvelope(emotion, t) * apex[f];
    truth.emotion_weight[f] = emotion.intensity * envelope;
    truth.mix_weight[f] = emotion.secondary ? emotion.secondary_weight * envelope : 0.0;
    for (int a = 0; a < kActionCount; ++a)
      act[a] += truth.emotion_weight[f] * primary[a] + truth.mix_weight[f] * secondary[a] + background(f, a) +
                truth.resting_offset[a];

    // Inhalation just before speech (mouth parts, nostrils flare); swallow in the post-roll; blinks.
    const double breath = truth.breath_amplitude * Gaussian(t, speech_start - 0.12, 0.1);
    act[kActJawOpen] += 2.5 * breath;
    act[kActLowerLipDepressLeft] += 0.8 * breath;
    act[kActLowerLipDepressRight] += 0.8 * breath;
    act[kActNostrilFlareLeft] += 0.6 * breath;
    act[kActNostrilFlareRight] += 0.6 * breath;
    if (truth.swallow_s >= 0) {
      const double swallow = Gaussian(t, truth.swallow_s, 0.12);
      act[kActLipPress] += 1.5 * swallow;
      act[kActJawOpen] -= 0.8 * swallow;
      act[kActChinRaise] += 2.0 * swallow;
      act[kActJawThrust] -= 0.4 * swallow;
    }
    double blink = 0.0;
    for (double centre : truth.blink_times_s)
      if (std::abs(t - centre) < 0.1) blink = std::max(blink, std::pow(std::cos(std::numbers::pi * (t - centre) / 0.2), 2));
    act[kActBlink] = blink;
    truth.actions.row(f) = Eigen::Map<const Eigen::RowVectorXd>(act.data(), kActionCount);
  }

  // Markers: neutral + scale · (basis · actions) + the non-linear jaw terms + sliding reference skin.
  const core::MarkerLayout& layout = actor.layout;
  const int markers = layout.size();
  Eigen::VectorXd neutral(3 * markers);
  for (int m = 0; m < markers; ++m) neutral.segment<3>(3 * m) = *layout.markers[static_cast<std::size_t>(m)].neutral_mm;
  const Eigen::MatrixXd scaled_basis = actor.scale * basis.matrix();
  const int corner_left = layout.FindFeaturePoint("8.3"), corner_right = layout.FindFeaturePoint("8.4");
  const int lower = layout.FindFeaturePoint("8.2"), upper = layout.FindFeaturePoint("8.1");
  const std::vector<SlidingReference> references = SlidingReferences(layout);
  truth.reference_markers.clear();
  for (const auto& reference : references) truth.reference_markers.push_back(reference.marker);
  truth.reference_slide.resize(frames, 3 * static_cast<Eigen::Index>(references.size()));
  take.markers_head.resize(frames, 3 * markers);
  take.mouth_opening_mm.assign(static_cast<std::size_t>(frames), 0.0);
  for (Eigen::Index f = 0; f < frames; ++f) {
    Eigen::VectorXd position = neutral + scaled_basis * truth.actions.row(f).transpose();
    const double jaw = std::max(0.0, truth.actions(f, kActJawOpen));
    // Wide openings pull the corners towards the midline and the lower lip back (quadratic).
    if (corner_left >= 0) position[3 * corner_left] -= actor.scale * 0.015 * jaw * jaw;
    if (corner_right >= 0) position[3 * corner_right] += actor.scale * 0.015 * jaw * jaw;
    if (lower >= 0) position[3 * lower + 2] -= actor.scale * 0.008 * jaw * jaw;
    ActionVector act{};
    Eigen::Map<Eigen::RowVectorXd>(act.data(), kActionCount) = truth.actions.row(f);
    for (std::size_t r = 0; r < references.size(); ++r) {
      const Eigen::Vector3d slide = ReferenceSlide(references[r].skin, act.data(), options, actor.scale);
      truth.reference_slide.row(f).segment<3>(3 * static_cast<Eigen::Index>(r)) = slide.transpose();
      position.segment<3>(3 * references[r].marker) += slide;
    }
    take.markers_head.row(f) = position.transpose();
    if (upper >= 0 && lower >= 0)
      take.mouth_opening_mm[static_cast<std::size_t>(f)] =
          std::max(0.0, (position[3 * upper + 1] - position[3 * lower + 1]) - (neutral[3 * upper + 1] - neutral[3 * lower + 1]));
  }
}

}  // namespace facecap::sim

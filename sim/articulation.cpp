#include "sim/articulation.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/articulation/second_order.h"
#include "core/error.h"

namespace facecap::sim {
namespace {

// Dominance decay rates of the cohen-massaro generator (s^-1 with α = 1). They are shared by all
// articulators, and the emotion's held posture is part of every class's target, so each FAP and
// each PCA score of a take is itself exactly a Cohen-Massaro trajectory over the same segments:
// this generator is the exact-recovery case for training (the second-order one is the realistic
// model-mismatch case, with its own per-articulator dynamics, posture fade-in and stress brows).
constexpr double kTheta = 35.0, kPhi = 45.0;

bool IsVowelClass(const std::string& name) {
  static const char* vowels[] = {"II", "IE", "EE", "YY", "UH", "OE", "UU", "OU", "AO", "AA", "A", "SCHWA"};
  for (const char* vowel : vowels)
    if (name == vowel) return true;
  return false;
}

}  // namespace

const char* ToString(ArticulationModel model) {
  return model == ArticulationModel::kCohenMassaro ? "cohen-massaro" : "second-order";
}

bool ParseArticulationModel(const std::string& text, ArticulationModel& model) {
  if (text == "second-order") model = ArticulationModel::kSecondOrder;
  else if (text == "cohen-massaro") model = ArticulationModel::kCohenMassaro;
  else return false;
  return true;
}

std::vector<double> GestureBoundaries(const std::vector<double>& acoustic_s, const std::vector<double>& shift_s,
                                      double min_gap_s) {
  if (shift_s.size() != acoustic_s.size())
    throw Error("gesture_shift_s has " + std::to_string(shift_s.size()) + " entries for " +
                std::to_string(acoustic_s.size()) + " phone boundaries");
  std::vector<double> times(acoustic_s.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    times[k] = std::max(acoustic_s[k] + shift_s[k], 0.0);
    if (k > 0) times[k] = std::max(times[k], times[k - 1] + min_gap_s);
  }
  return times;
}

ArticulatedTake Articulate(const ArticulationInput& input, const Actor& actor, const core::VisemeMap& visemes,
                           const FaceShapeBasis& basis) {
  const core::SpokenUtterance& utterance = *input.utterance;
  const EmotionStyle style = input.style ? *input.style : EmotionStyle::For(input.emotion);
  ArticulatedTake take;
  take.rate_hz = input.rate_hz;
  const double duration = input.pre_roll_s + utterance.duration_s() + input.post_roll_s;
  take.frames = std::max<std::int64_t>(1, std::llround(duration * input.rate_hz));
  const double end_s = take.frames / input.rate_hz;

  // Segments in take time; silence covers the pre- and post-roll.
  std::vector<std::string> phone_names;
  for (const auto& phone : utterance.phones) phone_names.push_back(phone.phone);
  if (auto unknown = visemes.UnknownPhones(core::PhoneSet::kEspeakSwedish, phone_names); !unknown.empty()) {
    std::string list;
    for (const auto& phone : unknown) list += (list.empty() ? "" : " ") + phone;
    throw Error("the viseme map " + visemes.source().string() + " has no class for espeak phone(s): " + list);
  }
  const int silence = visemes.silence_class();
  take.phones = {"phones", core::TierKind::kInterval, 0.0, end_s, {}, {}};
  take.words = {"words", core::TierKind::kInterval, 0.0, end_s, {}, {}};
  // The sound's boundaries, and the gestures' (the same unless the actor keeps its own clock).
  std::vector<double> acoustic;
  for (const auto& phone : utterance.phones) acoustic.push_back(input.pre_roll_s + phone.start_s);
  const double speech_end = input.pre_roll_s + utterance.duration_s();
  acoustic.push_back(speech_end);
  const std::vector<double> gesture =
      input.gesture_shift_s.empty() ? acoustic : GestureBoundaries(acoustic, input.gesture_shift_s);
  take.segments.push_back({0.0, gesture.front(), silence});
  take.phones.intervals.push_back({0.0, input.pre_roll_s, "_"});
  for (std::size_t k = 0; k < utterance.phones.size(); ++k) {
    const auto& phone = utterance.phones[k];
    const double start = input.pre_roll_s + phone.start_s, stop = input.pre_roll_s + phone.end_s;
    take.segments.push_back({gesture[k], gesture[k + 1], *visemes.Lookup(core::PhoneSet::kEspeakSwedish, phone.phone)});
    take.phones.intervals.push_back({start, stop, phone.phone});
  }
  take.segments.push_back({gesture.back(), end_s, silence});
  take.phones.intervals.push_back({speech_end, end_s, "_"});
  double cursor = 0.0;
  for (const auto& word : utterance.words) {
    const double start = input.pre_roll_s + word.start_s, stop = input.pre_roll_s + word.end_s;
    if (start > cursor) take.words.intervals.push_back({cursor, start, ""});
    take.words.intervals.push_back({start, stop, word.label});
    cursor = stop;
  }
  if (cursor < end_s) take.words.intervals.push_back({cursor, end_s, ""});
  // Stress: Swedish lexical stress falls mostly on the first syllable, so the first vowel of every
  // word of more than three letters carries a stressed syllable.
  for (std::size_t w = 0; w < utterance.words.size(); ++w) {
    if (utterance.words[w].label.size() <= 3) continue;
    for (const auto& phone : utterance.phones)
      if (phone.word_index == static_cast<int>(w) &&
          IsVowelClass(visemes.class_name(*visemes.Lookup(core::PhoneSet::kEspeakSwedish, phone.phone)))) {
        take.stress_times_s.push_back(input.pre_roll_s + 0.5 * (phone.start_s + phone.end_s));
        break;
      }
  }

  // Emotion-shaped targets per class: gains on the oral articulators (jaw has its own).
  VisemeTargets targets = VisemeTargets::ForClasses([&] {
    std::vector<std::string> names;
    for (int c = 0; c < visemes.class_count(); ++c) names.push_back(visemes.class_name(c));
    return names;
  }());
  for (auto& target : targets.target)
    for (int a = 0; a < kOralArticulators; ++a)
      target[a] *= style.articulation_gain * (a == kJawOpen ? style.jaw_gain : 1.0);

  std::vector<double> times(static_cast<std::size_t>(take.frames));
  for (std::int64_t f = 0; f < take.frames; ++f) times[static_cast<std::size_t>(f)] = f / input.rate_hz;
  take.articulators = Eigen::MatrixXd::Zero(take.frames, kArticulatorCount);
  if (input.model == ArticulationModel::kCohenMassaro) {
    take.cohen_massaro.per_articulator.resize(kArticulatorCount);
    for (int a = 0; a < kArticulatorCount; ++a) {
      core::CohenMassaroParameters& p = take.cohen_massaro.per_articulator[a];
      for (int c = 0; c < visemes.class_count(); ++c) {
        p.target.push_back((a < kOralArticulators ? targets.target[c][a] : 0.0) + style.offset[a]);
        // Slower movements (sad) mean wider dominance functions: rates scale with 1 / tempo.
        p.dominance.push_back({targets.dominance[c], kTheta / style.time_constant_scale,
                               kPhi / style.time_constant_scale, 1.0});
      }
      take.articulators.col(a) = core::EvaluateCohenMassaro(p, take.segments, times);
    }
  } else {
    const ArticulatorVector tau = ArticulatorTimeConstants();
    std::vector<double> per_frame(static_cast<std::size_t>(take.frames));
    for (int a = 0; a < kOralArticulators; ++a) {
      std::size_t segment = 0;
      for (std::int64_t f = 0; f < take.frames; ++f) {
        const double t = times[static_cast<std::size_t>(f)];
        while (segment + 1 < take.segments.size() && t >= take.segments[segment].end_s) ++segment;
        per_frame[static_cast<std::size_t>(f)] = targets.target[static_cast<std::size_t>(take.segments[segment].viseme)][a];
      }
      const auto response = core::CriticallyDampedResponse(per_frame, input.rate_hz, tau[a] * style.time_constant_scale,
                                                            targets.target[static_cast<std::size_t>(silence)][a]);
      take.articulators.col(a) = Eigen::Map<const Eigen::VectorXd>(response.data(), take.frames);
    }
  }
  // Second-order generator: held emotional posture, faded in over the pre-roll so the take starts
  // from a neutral face, and stress-linked brow raises (the cohen-massaro generator has the posture
  // in its targets and no brow gestures).
  for (std::int64_t f = 0; f < take.frames && input.model == ArticulationModel::kSecondOrder; ++f) {
    const double t = times[static_cast<std::size_t>(f)];
    const double fade = std::min(1.0, t / std::max(1e-9, input.pre_roll_s));
    const double blend = fade * fade * (3 - 2 * fade);
    for (int a = 0; a < kArticulatorCount; ++a) take.articulators(f, a) += blend * style.offset[a];
    double brow = 0;
    for (double s : take.stress_times_s) brow += std::exp(-0.5 * std::pow((t - s) / 0.08, 2));
    take.articulators(f, kBrowRaise) += (0.5 + style.stress_brow_mm) * brow;
  }

  // Markers: neutral + basis · articulators (the basis scales with the actor's size).
  const int markers = actor.layout.size();
  Eigen::VectorXd neutral(3 * markers);
  for (int m = 0; m < markers; ++m) neutral.segment<3>(3 * m) = *actor.layout.markers[static_cast<std::size_t>(m)].neutral_mm;
  take.markers_head.resize(take.frames, 3 * markers);
  take.mouth_opening_mm.resize(static_cast<std::size_t>(take.frames));
  const Eigen::MatrixXd scaled_basis = actor.scale * basis.matrix();
  const int upper = actor.layout.FindFeaturePoint("8.1"), lower = actor.layout.FindFeaturePoint("8.2");
  for (std::int64_t f = 0; f < take.frames; ++f) {
    take.markers_head.row(f) = (neutral + scaled_basis * take.articulators.row(f).transpose()).transpose();
    double opening = 0;
    if (upper >= 0 && lower >= 0)
      opening = (take.markers_head(f, 3 * upper + 1) - take.markers_head(f, 3 * lower + 1)) -
                (neutral[3 * upper + 1] - neutral[3 * lower + 1]);
    take.mouth_opening_mm[static_cast<std::size_t>(f)] = std::max(0.0, opening);
  }
  return take;
}

}  // namespace facecap::sim

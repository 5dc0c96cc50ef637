// The realistic actor (simulate --actor realistic) checked against its own truth: truth FAPs of
// full rank within every emotion, left/right asymmetry, emotion intensity that varies from
// utterance to utterance (so one utterance's mean FAPs do not name its emotion), reference skin
// that slides by the documented amounts, blinks and swallows where the truth says. The measured
// figures are printed (docs/simulator.md quotes them).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/textgrid.h"
#include "core/marker_layout.h"
#include "sim/actor_realistic.h"
#include "sim/skin_slide.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;

constexpr int kSentences = 10;
// A singular value of the centred truth FAP matrix counts towards the rank when it is at least
// this fraction of the largest one (a direction carrying ≥ 1 % of the main component's RMS).
constexpr double kRankThreshold = 0.01;

class RealisticActor : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    sim::SimulationOptions options =
        SmallSession(dir_->path() / "session", kSentences, {core::kAllEmotions.begin(), core::kAllEmotions.end()}, Seed());
    options.actor_model = sim::ActorModel::kRealistic;
    options.audio_rate_hz = 16000;  // the audio is not what these tests look at
    sim::Simulate(options);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Session() { return dir_->path() / "session"; }
  static std::string TakeId(int sentence, Emotion emotion) {
    char id[32];
    std::snprintf(id, sizeof id, "s%03d", sentence + 1);
    return std::string(id) + "-" + core::ToString(emotion) + "-1";
  }
  static fs::path Truth(int sentence, Emotion emotion) { return Session() / "truth" / TakeId(sentence, emotion); }
  static TempDir* dir_;
};
TempDir* RealisticActor::dir_ = nullptr;

int Column(const Csv& csv, const std::string& name) {
  const auto it = std::find(csv.header.begin(), csv.header.end(), name);
  EXPECT_NE(it, csv.header.end()) << "no column " << name;
  return it == csv.header.end() ? 0 : static_cast<int>(it - csv.header.begin());
}

TEST_F(RealisticActor, TakeIdsAreTheOnesTheTestsRead) {
  ASSERT_TRUE(fs::exists(Truth(0, Emotion::kNeutral) / "faps.csv")) << "prompt ids are not s001…";
  EXPECT_EQ(ReadJson(Session() / "session.json")["actor"], "realistic");
  for (const char* file : {"actions.csv", "reference_slide.csv", "emotion.json"})
    EXPECT_TRUE(fs::exists(Truth(kSentences - 1, Emotion::kAngry) / file)) << file;
}

TEST_F(RealisticActor, TruthFapsHaveFullRankWithinEveryEmotion) {
  for (Emotion emotion : core::kAllEmotions) {
    std::vector<Eigen::MatrixXd> parts;
    Eigen::Index rows = 0;
    for (int s = 0; s < kSentences; ++s) {
      const Csv faps = ReadCsv(Truth(s, emotion) / "faps.csv");
      parts.push_back(faps.values.rightCols(faps.values.cols() - 1));  // without the frame column
      rows += parts.back().rows();
    }
    Eigen::MatrixXd all(rows, parts.front().cols());
    Eigen::Index row = 0;
    for (const auto& part : parts) {
      all.middleRows(row, part.rows()) = part;
      row += part.rows();
    }
    all.rowwise() -= all.colwise().mean();
    const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(all).singularValues();
    const int rank = static_cast<int>((sigma.array() >= kRankThreshold * sigma[0]).count());
    const Eigen::VectorXd variance = sigma.array().square() / sigma.squaredNorm();
    int for99 = 0;
    for (double cumulative = 0; cumulative < 0.99 && for99 < variance.size(); ++for99) cumulative += variance[for99];
    double first10 = variance.head(10).sum();
    std::printf("%-9s frames %5lld rank %2d (σ ≥ %.2f σ1)  PCs for 99 %%: %2d  10 PCs: %.1f %%  variance %%:",
                core::ToString(emotion), static_cast<long long>(rows), rank, kRankThreshold, for99, 100 * first10);
    for (int k = 0; k < 12; ++k) std::printf(" %.1f", 100 * variance[k]);
    std::printf("\n");
    // 38 FAP columns, 10 of them copies (inner = outer lip FAPs 51–60): at most 28 independent.
    EXPECT_GE(rank, 20) << core::ToString(emotion);
    // The simple actor's rank is ≤ 8 within an emotion, so 8 components hold all of its truth.
    EXPECT_GE(for99, 9) << core::ToString(emotion);
  }
}

TEST_F(RealisticActor, LeftAndRightSidesDiffer) {
  // Corner raise (FAP 12 left, 13 right) and corner stretch (6, 7): the relative RMS of their
  // difference over all takes; the simple actor's face is symmetric (0 up to rounding).
  double difference_raise = 0, sum_raise = 0, difference_stretch = 0, sum_stretch = 0;
  for (Emotion emotion : core::kAllEmotions)
    for (int s = 0; s < kSentences; ++s) {
      const Csv faps = ReadCsv(Truth(s, emotion) / "faps.csv");
      const Eigen::VectorXd l12 = faps.values.col(Column(faps, "fap12")), r13 = faps.values.col(Column(faps, "fap13"));
      const Eigen::VectorXd l6 = faps.values.col(Column(faps, "fap6")), r7 = faps.values.col(Column(faps, "fap7"));
      difference_raise += (l12 - r13).squaredNorm();
      sum_raise += (0.5 * (l12 + r13)).squaredNorm();
      difference_stretch += (l6 - r7).squaredNorm();
      sum_stretch += (0.5 * (l6 + r7)).squaredNorm();
    }
  const double raise = std::sqrt(difference_raise / sum_raise), stretch = std::sqrt(difference_stretch / sum_stretch);
  std::printf("left-right relative RMS difference: corner raise (fap12 vs fap13) %.2f, corner stretch (fap6 vs fap7) %.2f\n",
              raise, stretch);
  EXPECT_GT(raise, 0.15);
  EXPECT_GT(stretch, 0.15);
  // And the truth's side gains say which side is stronger: the corner lift's sign matches.
  const auto gains = ReadJson(Session() / "truth" / "session.json")["realistic_actor"]["side_gain"];
  EXPECT_NE(gains["corner_lift_left"].get<double>(), gains["corner_lift_right"].get<double>());
  EXPECT_NEAR(gains["corner_lift_left"].get<double>() + gains["corner_lift_right"].get<double>(), 2.0, 1e-12);
}

TEST_F(RealisticActor, EmotionIntensityVariesAcrossAndWithinUtterances) {
  std::vector<double> intensities, rates;
  int mixed = 0, weak = 0, strong = 0, emotional = 0, relaxed = 0;
  for (Emotion emotion : core::kAllEmotions)
    for (int s = 0; s < kSentences; ++s) {
      const auto truth = ReadJson(Truth(s, emotion) / "emotion.json");
      rates.push_back(truth["rate_factor"]);
      if (!truth["secondary"].is_null()) ++mixed;
      if (emotion == Emotion::kNeutral) {
        EXPECT_EQ(truth["intensity"].get<double>(), 0.0);
        continue;
      }
      ++emotional;
      const double intensity = truth["intensity"];
      intensities.push_back(intensity);
      weak += intensity < 0.45;
      strong += intensity > 0.55;
      // Within the utterance: the per-frame weight is intensity × the recorded onset/apex/offset
      // envelope × an apex wander of ±12 % (σ), and the envelope does rise and fall.
      sim::UtteranceEmotion process;
      process.intensity = intensity;
      process.onset_s = truth["onset_s"];
      process.onset_duration_s = truth["onset_duration_s"];
      process.offset_s = truth["offset_s"];
      process.offset_duration_s = truth["offset_duration_s"];
      process.end_level = truth["end_level"];
      const Csv actions = ReadCsv(Truth(s, emotion) / "actions.csv");
      const Eigen::VectorXd weight = actions.values.col(Column(actions, "emotion_weight"));
      const double end_s = static_cast<double>(weight.size() - 1) / 60.0;
      EXPECT_LT(sim::EmotionEnvelope(process, 0.0), 0.5) << TakeId(s, emotion) << ": no onset";
      relaxed += sim::EmotionEnvelope(process, end_s) < 0.75;
      EXPECT_GT(sim::EmotionEnvelope(process, process.offset_s), 0.99) << TakeId(s, emotion) << ": no apex";
      for (Eigen::Index f = 0; f < weight.size(); ++f)
        if (const double envelope = sim::EmotionEnvelope(process, static_cast<double>(f) / 60.0); envelope > 0.1) {
          ASSERT_NEAR(weight[f] / (intensity * envelope), 1.0, 0.5) << TakeId(s, emotion) << " frame " << f;
        }
    }
  auto sd = [](const std::vector<double>& values) {
    double mean = 0, square = 0;
    for (double v : values) mean += v / static_cast<double>(values.size());
    for (double v : values) square += (v - mean) * (v - mean) / static_cast<double>(values.size() - 1);
    return std::sqrt(square);
  };
  std::printf("intensity over %d emotional utterances: sd %.3f (documented ≈ 0.27), %d weak, %d strong, %d of %zu mixed; "
              "rate factor sd %.3f; %d relaxed by the end\n",
              emotional, sd(intensities), weak, strong, mixed, rates.size(), sd(rates), relaxed);
  EXPECT_GT(sd(intensities), 0.18);
  EXPECT_LT(sd(intensities), 0.38);
  EXPECT_GE(weak, emotional / 10);
  EXPECT_GE(strong, emotional / 2);
  EXPECT_GE(mixed, static_cast<int>(rates.size()) / 8);
  EXPECT_GT(sd(rates), 0.04);
  EXPECT_GE(relaxed, emotional * 9 / 10) << "takes whose emotion has mostly faded by the last frame";
}

TEST_F(RealisticActor, OneUtterancesMeanFapsDoNotNameItsEmotion) {
  // Nearest-mean classifier: class means of per-utterance mean FAP vectors from the first half of
  // the sentences, tested on the other half (held-out sentences). On the simple actor the held
  // postures make this 100 %.
  std::map<Emotion, Eigen::VectorXd> means;
  std::vector<std::pair<Emotion, Eigen::VectorXd>> tests;
  for (Emotion emotion : core::kAllEmotions)
    for (int s = 0; s < kSentences; ++s) {
      const Csv faps = ReadCsv(Truth(s, emotion) / "faps.csv");
      const Eigen::VectorXd mean = faps.values.rightCols(faps.values.cols() - 1).colwise().mean().transpose();
      if (s < kSentences / 2) {
        auto [it, added] = means.try_emplace(emotion, Eigen::VectorXd::Zero(mean.size()));
        it->second += mean / (kSentences / 2);
      } else {
        tests.emplace_back(emotion, mean);
      }
    }
  int correct = 0;
  for (const auto& [truth, features] : tests) {
    Emotion best = Emotion::kNeutral;
    double best_distance = INFINITY;
    for (const auto& [emotion, mean] : means)
      if (const double d = (features - mean).squaredNorm(); d < best_distance) best_distance = d, best = emotion;
    correct += best == truth;
  }
  const double accuracy = static_cast<double>(correct) / static_cast<double>(tests.size());
  std::printf("nearest-mean classifier on held-out utterances' mean FAPs: %d of %zu = %.0f %% (chance 14 %%)\n", correct,
              tests.size(), 100 * accuracy);
  EXPECT_LT(accuracy, 0.85);
  EXPECT_GT(accuracy, 1.0 / 7.0);  // still above chance: the emotion is there, just not a constant
}

TEST_F(RealisticActor, ReferenceSkinSlidesByTheDocumentedAmounts) {
  const core::MarkerLayout layout = core::MarkerLayout::Load(Session() / "layout.json");
  const auto references = sim::SlidingReferences(layout);
  const sim::RealisticActorOptions options;
  const double scale = ReadJson(Session() / "truth" / "session.json")["actor_scale"];
  double forehead_max = 0, ear_max = 0, forehead_surprised_max = 0;
  for (Emotion emotion : core::kAllEmotions)
    for (int s = 0; s < kSentences; ++s) {
      const Csv slide = ReadCsv(Truth(s, emotion) / "reference_slide.csv");
      const Csv markers = ReadCsv(Truth(s, emotion) / "markers_head.csv");
      const Csv actions = ReadCsv(Truth(s, emotion) / "actions.csv");
      ASSERT_EQ(slide.values.rows(), markers.values.rows());
      for (const auto& reference : references) {
        const auto& marker = layout.markers[static_cast<std::size_t>(reference.marker)];
        const int column = Column(slide, marker.name + "_dx"), position = Column(markers, marker.name + "_x");
        for (Eigen::Index f = 0; f < slide.values.rows(); ++f) {
          const Eigen::Vector3d moved = slide.values.row(f).segment<3>(column).transpose();
          // The truth slide is what the head-frame truth marker did.
          const Eigen::Vector3d offset = markers.values.row(f).segment<3>(position).transpose() - *marker.neutral_mm;
          ASSERT_LT((moved - offset).norm(), 1e-9) << marker.name << " frame " << f;
          // And it follows the documented formula from the actions.
          sim::ActionVector act{};
          for (int a = 0; a < sim::kActionCount; ++a) act[a] = actions.values(f, 1 + a);
          ASSERT_LT((moved - sim::ReferenceSlide(reference.skin, act.data(), options, scale)).norm(), 1e-9);
          if (reference.skin == sim::ReferenceSkin::kEar) ear_max = std::max(ear_max, moved.norm());
          if (reference.skin == sim::ReferenceSkin::kForeheadLeft || reference.skin == sim::ReferenceSkin::kForeheadRight) {
            forehead_max = std::max(forehead_max, moved.norm());
            if (emotion == Emotion::kSurprised) forehead_surprised_max = std::max(forehead_surprised_max, moved.norm());
          }
        }
      }
    }
  std::printf("reference slide: forehead max %.2f mm (surprised %.2f mm), ear max %.2f mm\n", forehead_max,
              forehead_surprised_max, ear_max);
  int foreheads = 0, ears = 0;
  for (const auto& reference : references) {
    foreheads += reference.skin == sim::ReferenceSkin::kForeheadLeft || reference.skin == sim::ReferenceSkin::kForeheadRight;
    ears += reference.skin == sim::ReferenceSkin::kEar;
  }
  EXPECT_EQ(foreheads, 2);  // paper29: ForeheadLeft, ForeheadRight, LeftEar, RightEar
  EXPECT_EQ(ears, 2);
  EXPECT_GT(forehead_surprised_max, 1.5);  // brow raises of 4–9 mm, 45 % of it under the references
  EXPECT_LT(forehead_max, 6.0);
  EXPECT_GT(ear_max, 0.1);
  EXPECT_LT(ear_max, 1.0);  // 3 % of jaw openings that stay under ~20 mm (× √1.25 for the downward part)
}

TEST_F(RealisticActor, BlinksAndSwallowsAreWhereTheTruthSays) {
  int swallows = 0, takes = 0, blinks = 0;
  double seconds = 0;
  for (Emotion emotion : core::kAllEmotions)
    for (int s = 0; s < kSentences; ++s) {
      const auto truth = ReadJson(Truth(s, emotion) / "emotion.json");
      const Csv actions = ReadCsv(Truth(s, emotion) / "actions.csv");
      const Eigen::Index frames = actions.values.rows();
      ++takes;
      seconds += static_cast<double>(frames) / 60.0;
      for (double t : truth["blink_times_s"]) {
        ++blinks;
        const auto f = std::min<Eigen::Index>(frames - 1, std::llround(t * 60.0));
        EXPECT_GT(actions.values(f, 1 + sim::kActBlink), 0.7) << TakeId(s, emotion) << " blink at " << t;
      }
      if (!truth["swallow_s"].is_null()) {
        ++swallows;
        const auto f = std::min<Eigen::Index>(frames - 1, std::llround(truth["swallow_s"].get<double>() * 60.0));
        // The chin raiser carries a 2 mm Gaussian pulse (σ 0.12 s) on top of slower movements:
        // its peak stands out from the values 0.25 s either side (where the pulse is down to 11 %).
        const Eigen::VectorXd chin = actions.values.col(1 + sim::kActChinRaise);
        const double around = 0.5 * (chin[std::max<Eigen::Index>(0, f - 15)] + chin[std::min<Eigen::Index>(frames - 1, f + 15)]);
        EXPECT_GT(chin[f] - around, 0.8) << TakeId(s, emotion);
      }
    }
  std::printf("%d blinks in %.0f s (%.2f /s), swallows in %d of %d takes\n", blinks, seconds, blinks / seconds, swallows, takes);
  EXPECT_NEAR(blinks / seconds, 0.3 / (1 + 0.3 * 0.3), 0.1);  // Poisson 0.3/s with a 0.3 s refractory gap
  EXPECT_GT(swallows, takes / 8);
  EXPECT_LT(swallows, takes * 6 / 10);
}

TEST(RealisticActorOptions, BadCombinationsFailBeforeAnyWork) {
  TempDir dir;
  sim::SimulationOptions options = SmallSession(dir.path() / "s", 1, {Emotion::kNeutral}, Seed());
  options.actor_model = sim::ActorModel::kRealistic;
  options.articulation = sim::ArticulationModel::kCohenMassaro;
  try {
    sim::Simulate(options);
    FAIL() << "realistic + cohen-massaro accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("actor"), std::string::npos) << e.what();
  }
  options.articulation = sim::ArticulationModel::kSecondOrder;
  options.realistic.mix_probability = 1.5;
  try {
    sim::Simulate(options);
    FAIL() << "mix_probability 1.5 accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("mix_probability"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir.path() / "s" / "session.json"));
}

// The movements keep their own clock: the gestures lead the sound by 10–60 ms per utterance, and
// each boundary differs by a further ≈ 15 ms, so the aligner's labels (from the audio) and the
// articulation do not share one clock.
TEST_F(RealisticActor, GesturesLeadTheSoundOnTheirOwnClock) {
  const sim::RealisticActorOptions defaults;
  int takes = 0;
  double pooled_sd = 0.0;
  for (int s = 0; s < kSentences; ++s) {
    const core::Annotation phones = io::ReadTextGrid(Truth(s, Emotion::kHappy) / "phones.TextGrid");
    const core::Annotation gestures = io::ReadTextGrid(Truth(s, Emotion::kHappy) / "gestures.TextGrid");
    const core::LabelTier* sound = phones.FindTier("phones");
    const core::LabelTier* moves = gestures.FindTier("gestures");
    ASSERT_TRUE(sound && moves);
    ASSERT_EQ(sound->intervals.size(), moves->intervals.size());
    std::vector<double> shifts;  // the speech's boundaries (not the take's start and end)
    for (std::size_t k = 1; k < sound->intervals.size(); ++k) {
      ASSERT_EQ(sound->intervals[k].label, moves->intervals[k].label);
      shifts.push_back(moves->intervals[k].start_s - sound->intervals[k].start_s);
    }
    double mean = 0.0, square = 0.0;
    for (double d : shifts) mean += d / shifts.size();
    for (double d : shifts) square += (d - mean) * (d - mean) / (shifts.size() - 1);
    // The lead, within what the 3 σ clip and the 10 ms order rule can add.
    EXPECT_LT(mean, -defaults.gesture_lead_min_s + 0.01) << s;
    EXPECT_GT(mean, -defaults.gesture_lead_max_s - 0.01) << s;
    pooled_sd += std::sqrt(square);
    ++takes;
  }
  pooled_sd /= takes;
  std::printf("gestures: boundaries' own spread %.1f ms (σ %.0f ms drawn)\n", 1e3 * pooled_sd, 1e3 * defaults.gesture_jitter_s);
  EXPECT_NEAR(pooled_sd, defaults.gesture_jitter_s, 0.005);
}

TEST_F(RealisticActor, PhonesHaveDurationsOfTheirOwn) {
  // truth/<take>/phone_timing.csv holds espeak-ng's durations beside the drawn ones; the truth
  // phones (and so the audio, the aligner and the gestures) have the drawn ones.
  const sim::PhoneTimingOptions defaults;
  std::vector<double> consonants, stressed, final_stressed;
  double largest_change = 0.0;
  for (Emotion emotion : core::kAllEmotions)
    for (int s = 0; s < kSentences; ++s) {
      const Csv timing = ReadCsv(Truth(s, emotion) / "phone_timing.csv");
      const core::Annotation grid = io::ReadTextGrid(Truth(s, emotion) / "phones.TextGrid");
      const core::LabelTier* phones = grid.FindTier("phones");
      ASSERT_TRUE(phones);
      // The grid has the pre- and post-roll silences around the utterance's phones.
      ASSERT_EQ(static_cast<std::size_t>(timing.values.rows()) + 2, phones->intervals.size()) << TakeId(s, emotion);
      const double rate_factor = ReadJson(Truth(s, emotion) / "emotion.json")["rate_factor"].get<double>();
      const int kind = Column(timing, "kind"), final = Column(timing, "phrase_final"), start = Column(timing, "start_s"),
                end = Column(timing, "end_s"), espeak = Column(timing, "espeak_s"), drawn = Column(timing, "drawn_s"),
                rate = Column(timing, "rate");
      for (Eigen::Index k = 0; k < timing.values.rows(); ++k) {
        const auto& interval = phones->intervals[static_cast<std::size_t>(k) + 1];
        EXPECT_NEAR(interval.start_s, timing.values(k, start), 2e-6) << TakeId(s, emotion) << " phone " << k;
        EXPECT_NEAR(interval.end_s, timing.values(k, end), 2e-6) << TakeId(s, emotion) << " phone " << k;
        EXPECT_NEAR(timing.values(k, rate), 1.0 / rate_factor, 1e-5) << "the rate is one factor of the model";
        const double espeak_s = timing.values(k, espeak);
        largest_change = std::max(largest_change, std::abs(timing.values(k, drawn) - espeak_s));
        if (espeak_s < 0.040) continue;  // the floor at min_phone_s never binds above this
        const double log_ratio = std::log(timing.values(k, drawn) / (espeak_s * timing.values(k, rate)));
        const auto phone_kind = static_cast<sim::PhoneKind>(std::lround(timing.values(k, kind)));
        const bool phrase_final = timing.values(k, final) != 0;
        if (phone_kind == sim::PhoneKind::kConsonant && !phrase_final) consonants.push_back(log_ratio);
        if (phone_kind == sim::PhoneKind::kStressedVowel) (phrase_final ? final_stressed : stressed).push_back(log_ratio);
      }
    }
  auto mean = [](const std::vector<double>& x) {
    double sum = 0.0;
    for (double v : x) sum += v;
    return sum / static_cast<double>(x.size());
  };
  const double m = mean(consonants);
  double square = 0.0;
  for (double v : consonants) square += (v - m) * (v - m) / static_cast<double>(consonants.size() - 1);
  const double sd = std::sqrt(square), model_sd = std::hypot(defaults.phone_sd, defaults.tempo_sd);
  const double lengthening = std::exp(mean(final_stressed) - mean(stressed));
  ASSERT_GT(consonants.size(), 500u);
  ASSERT_GT(final_stressed.size(), 40u);
  EXPECT_NEAR(sd, model_sd, 0.15 * model_sd);
  EXPECT_GT(lengthening, 1.25);
  EXPECT_LT(lengthening, 1.55);
  EXPECT_GT(largest_change, 0.03) << "the sound's durations are not espeak-ng's";
  std::printf("phone timing: consonants' log(drawn/espeak/rate) SD %.3f (model %.3f, %zu phones); phrase-final "
              "stressed vowels × %.2f (%zu) against the other stressed ones\n",
              sd, model_sd, consonants.size(), lengthening, final_stressed.size());
}

}  // namespace
}  // namespace facecap::test

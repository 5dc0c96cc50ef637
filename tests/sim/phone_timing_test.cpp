// The realistic actor's phone durations (sim/phone_timing.h) and the WSOLA time stretch that gives
// espeak-ng's audio those durations (sim/time_stretch.h): the drawn durations depart from espeak's
// by the documented distribution, the stretched audio has the requested length per segment and
// keeps its content (silence stays silent, vowels keep their level, pitch and spectral centroid),
// and a stretched pure tone keeps its frequency without gaps. Measured figures are printed
// (docs/simulator.md quotes them).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/speech/espeak_frontend.h"
#include "core/speech/prompts.h"
#include "core/speech/viseme_map.h"
#include "sim/phone_timing.h"
#include "sim/time_stretch.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRate = 22050.0;

std::vector<float> Tone(double frequency_hz, std::int64_t samples, double amplitude, double phase = 0.0) {
  std::vector<float> tone(static_cast<std::size_t>(samples));
  for (std::int64_t i = 0; i < samples; ++i)
    tone[static_cast<std::size_t>(i)] = static_cast<float>(amplitude * std::sin(2 * kPi * frequency_hz * i / kRate + phase));
  return tone;
}

double Rms(std::span<const float> x) {
  if (x.empty()) return 0.0;
  double sum = 0.0;
  for (float v : x) sum += static_cast<double>(v) * v;
  return std::sqrt(sum / static_cast<double>(x.size()));
}

// Frequency from upward zero crossings (linearly interpolated), first to last.
double ZeroCrossingFrequency(std::span<const float> x, double rate_hz) {
  std::vector<double> crossings;
  for (std::size_t i = 1; i < x.size(); ++i)
    if (x[i - 1] < 0 && x[i] >= 0) crossings.push_back(static_cast<double>(i - 1) + x[i - 1] / (x[i - 1] - x[i]));
  if (crossings.size() < 2) return 0.0;
  return rate_hz * static_cast<double>(crossings.size() - 1) / (crossings.back() - crossings.front());
}

// Power-weighted mean frequency (50 Hz – 5 kHz) of the mean power spectrum of 20 ms Hann frames
// at half-frame steps (Welch): the long-term spectrum, which a time stretch must keep.
double SpectralCentroid(std::span<const float> x, double rate_hz) {
  const std::size_t n = static_cast<std::size_t>(0.020 * rate_hz);
  std::vector<double> power;
  for (std::size_t start = 0; start + n <= x.size(); start += n / 2) {
    std::size_t bin = 0;
    for (double f = 50.0; f <= 5000.0; f += 25.0, ++bin) {
      double re = 0.0, im = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double w = 0.5 - 0.5 * std::cos(2 * kPi * static_cast<double>(i) / static_cast<double>(n));
        re += w * x[start + i] * std::cos(2 * kPi * f * static_cast<double>(i) / rate_hz);
        im -= w * x[start + i] * std::sin(2 * kPi * f * static_cast<double>(i) / rate_hz);
      }
      if (power.size() <= bin) power.push_back(0.0);
      power[bin] += re * re + im * im;
    }
  }
  double weighted = 0.0, total = 0.0;
  for (std::size_t bin = 0; bin < power.size(); ++bin) {
    weighted += (50.0 + 25.0 * static_cast<double>(bin)) * power[bin];
    total += power[bin];
  }
  return total > 0 ? weighted / total : 0.0;
}

// Fundamental from the normalised autocorrelation's highest peak for lags of 70–400 Hz.
double AutocorrelationPitch(std::span<const float> x, double rate_hz) {
  const int min_lag = static_cast<int>(rate_hz / 400.0), max_lag = static_cast<int>(rate_hz / 70.0);
  double best = -1.0;
  std::vector<double> correlation;
  for (int lag = min_lag; lag <= max_lag && static_cast<std::size_t>(lag) < x.size() / 2; ++lag) {
    double dot = 0.0, e0 = 0.0, e1 = 0.0;
    for (std::size_t i = 0; i + static_cast<std::size_t>(lag) < x.size(); ++i) {
      dot += static_cast<double>(x[i]) * x[i + static_cast<std::size_t>(lag)];
      e0 += static_cast<double>(x[i]) * x[i];
      e1 += static_cast<double>(x[i + static_cast<std::size_t>(lag)]) * x[i + static_cast<std::size_t>(lag)];
    }
    correlation.push_back(dot / std::sqrt(e0 * e1 + 1e-30));
    best = std::max(best, correlation.back());
  }
  // The shortest lag close to the best: a period, not a multiple of it.
  for (std::size_t i = 0; i < correlation.size(); ++i)
    if (correlation[i] >= 0.9 * best) return rate_hz / static_cast<double>(min_lag + static_cast<int>(i));
  return 0.0;
}

// Median over 30 ms frames (half-frame steps) of their autocorrelation pitch.
double MedianPitch(std::span<const float> x, double rate_hz) {
  const std::size_t n = static_cast<std::size_t>(0.030 * rate_hz);
  std::vector<double> pitches;
  for (std::size_t start = 0; start + n <= x.size(); start += n / 2)
    pitches.push_back(AutocorrelationPitch(x.subspan(start, n), rate_hz));
  if (pitches.empty()) return AutocorrelationPitch(x, rate_hz);
  std::nth_element(pitches.begin(), pitches.begin() + static_cast<std::ptrdiff_t>(pitches.size() / 2), pitches.end());
  return pitches[pitches.size() / 2];
}

std::span<const float> Part(const std::vector<float>& x, double start_s, double end_s) {
  const auto a = static_cast<std::size_t>(std::clamp(std::llround(start_s * kRate), 0LL, static_cast<long long>(x.size())));
  const auto b = static_cast<std::size_t>(std::clamp(std::llround(end_s * kRate), static_cast<long long>(a),
                                                     static_cast<long long>(x.size())));
  return std::span<const float>(x).subspan(a, b - a);
}

TEST(TimeStretch, PureToneKeepsItsFrequencyAndHasNoGaps) {
  std::mt19937_64 rng = Rng(1);
  const double frequency = std::uniform_real_distribution<double>(150.0, 400.0)(rng);
  const double amplitude = 0.5, tone_rms = amplitude / std::sqrt(2.0);
  const std::vector<float> tone = Tone(frequency, static_cast<std::int64_t>(kRate), amplitude);
  for (double factor : {1.5, 0.7}) {
    const auto samples = static_cast<std::int64_t>(std::llround(factor * kRate));
    const std::vector<float> stretched = sim::TimeStretch(tone, kRate, samples);
    ASSERT_EQ(static_cast<std::int64_t>(stretched.size()), samples);
    const double measured = ZeroCrossingFrequency(stretched, kRate);
    EXPECT_NEAR(measured / frequency, 1.0, 0.01) << "×" << factor << " of a " << frequency << " Hz tone";
    double lowest = 1e9;
    const std::size_t frame = static_cast<std::size_t>(0.010 * kRate);
    for (std::size_t start = 0; start + frame <= stretched.size(); start += frame)
      lowest = std::min(lowest, Rms(std::span<const float>(stretched).subspan(start, frame)));
    EXPECT_GE(lowest, 0.8 * tone_rms) << "×" << factor << ": a 10 ms frame fell to " << lowest / tone_rms << " of the tone";
    std::printf("tone %.1f Hz ×%.1f: %.2f Hz (%.3f %%), lowest 10 ms RMS %.3f of the tone's\n", frequency, factor,
                measured, 100 * (measured / frequency - 1), lowest / tone_rms);
  }
}

TEST(TimeStretch, SegmentsLandWhereTheBoundsPutThem) {
  // Silence and tones alternate; each segment is stretched by its own factor. The tones' onsets
  // and offsets in the output (envelope crossing half the tone's RMS) sit within one hop of the
  // requested bounds, and nothing else crosses (no gap inside a tone, no sound in a silence).
  std::mt19937_64 rng = Rng(2);
  std::uniform_real_distribution<double> length(0.06, 0.20), factor(0.6, 1.7), pitch(120.0, 350.0);
  std::vector<float> input;
  std::vector<std::int64_t> in_bounds{0}, out_bounds{0};
  const double amplitude = 0.4;
  for (int segment = 0; segment < 12; ++segment) {
    const auto samples = static_cast<std::int64_t>(length(rng) * kRate);
    const std::vector<float> part = segment % 2 ? Tone(pitch(rng), samples, amplitude) : std::vector<float>(samples, 0.0f);
    input.insert(input.end(), part.begin(), part.end());
    in_bounds.push_back(static_cast<std::int64_t>(input.size()));
    out_bounds.push_back(out_bounds.back() + std::llround(samples * factor(rng)));
  }
  const sim::TimeStretchOptions options;
  const std::vector<float> output = sim::StretchSegments(input, kRate, in_bounds, out_bounds, options);
  ASSERT_EQ(static_cast<std::int64_t>(output.size()), out_bounds.back());
  // Envelope: RMS over ±2 ms. Away from every bound by more than one hop (plus the envelope's own
  // ±2 ms), a tone segment's envelope stays above half the tone's RMS and a silent one's below it.
  const int smooth = static_cast<int>(0.002 * kRate);
  const double threshold = 0.5 * amplitude / std::sqrt(2.0);
  auto loud = [&](std::int64_t i) {
    const std::int64_t a = std::max<std::int64_t>(0, i - smooth);
    const std::int64_t b = std::min<std::int64_t>(static_cast<std::int64_t>(output.size()), i + smooth + 1);
    return Rms(std::span<const float>(output).subspan(static_cast<std::size_t>(a), static_cast<std::size_t>(b - a))) >
           threshold;
  };
  const auto hop = static_cast<std::int64_t>(std::llround(0.5 * options.window_s * kRate));
  double worst = 0.0;  // farthest a sample of the wrong state lies from its segment's bounds
  for (std::size_t k = 0; k + 1 < out_bounds.size(); ++k) {
    const bool tone = k % 2 == 1;
    int wrong = 0;
    for (std::int64_t i = out_bounds[k]; i < out_bounds[k + 1]; ++i) {
      if (loud(i) == tone) continue;
      const std::int64_t distance = std::min(i - out_bounds[k], out_bounds[k + 1] - 1 - i);
      if (k > 0 && k + 2 < out_bounds.size()) worst = std::max(worst, static_cast<double>(distance));
      if (distance > hop + smooth && ((k > 0 || i >= hop) && (k + 2 < out_bounds.size() || i < out_bounds.back() - hop))) ++wrong;
    }
    EXPECT_EQ(wrong, 0) << "segment " << k << (tone ? " (tone)" : " (silence)") << ": samples more than a hop inside it "
                        << "that are not " << (tone ? "loud" : "silent");
  }
  std::printf("segment bounds: content within %.1f ms of the requested bounds (hop %.1f ms)\n", 1e3 * worst / kRate,
              1e3 * static_cast<double>(hop) / kRate);
}

TEST(TimeStretch, BadBoundsAndOptionsAreNamed) {
  const std::vector<float> input(100, 0.0f);
  const std::vector<std::int64_t> good{0, 50, 100}, unordered{0, 60, 60}, out{0, 40, 90};
  EXPECT_THROW(sim::StretchSegments(input, kRate, unordered, out), Error);
  try {
    sim::StretchSegments(input, kRate, good, std::vector<std::int64_t>{0, 40});
    ADD_FAILURE() << "no error for bounds of two sizes";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("3 input bounds but 2 output bounds"), std::string::npos) << error.what();
  }
  sim::TimeStretchOptions options;
  options.search_s = 0.05;
  try {
    options.Check();
    ADD_FAILURE() << "no error for a search wider than the window";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("time_stretch.search_s = 0.05 must be in [0, window_s]"), std::string::npos)
        << error.what();
  }
}

class PhoneTiming : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    utterances_ = new std::vector<core::SpokenUtterance>;
    core::EspeakFrontEnd espeak;
    const std::vector<core::Prompt> prompts = core::DefaultPrompts();
    for (std::size_t p = 0; p < 10 && p < prompts.size(); ++p) utterances_->push_back(espeak.Speak(prompts[p].text, {}));
    // Phrases with pauses inside (the prompts are single clauses).
    for (const char* text : {"Ja, det var en gång, för länge sedan, en flicka som hette Anna.",
                             "Om du kommer i morgon, så går vi till sjön, och sedan hem."})
      utterances_->push_back(espeak.Speak(text, {}));
  }
  static void TearDownTestSuite() { delete utterances_; }
  static std::vector<core::SpokenUtterance>* utterances_;
  const core::VisemeMap visemes_ = core::VisemeMap::Default();
};
std::vector<core::SpokenUtterance>* PhoneTiming::utterances_ = nullptr;

double Mean(const std::vector<double>& x) { return std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size()); }
double Sd(const std::vector<double>& x) {
  const double m = Mean(x);
  double sum = 0.0;
  for (double v : x) sum += (v - m) * (v - m);
  return std::sqrt(sum / static_cast<double>(x.size() - 1));
}

TEST_F(PhoneTiming, DrawnDurationsDepartFromEspeaksByTheDocumentedDistribution) {
  const sim::PhoneTimingOptions options;
  std::mt19937_64 rng = Rng(3);
  std::uniform_real_distribution<double> rate(0.85, 1.15);
  // log(drawn / (espeak · rate)): what the stress, phrase-final, tempo and per-phone factors did.
  std::vector<double> consonants, pauses, stressed, unstressed, final_stressed;
  for (int draw = 0; draw < 30; ++draw)
    for (const core::SpokenUtterance& utterance : *utterances_) {
      const sim::PhoneTiming timing = sim::DrawPhoneTiming(utterance, visemes_, rate(rng), options, rng);
      ASSERT_EQ(timing.phones.size(), utterance.phones.size());
      for (std::size_t k = 0; k < timing.phones.size(); ++k) {
        const sim::PhoneDuration& d = timing.phones[k];
        EXPECT_NEAR(d.espeak_s, utterance.phones[k].end_s - utterance.phones[k].start_s, 1e-12);
        // The floor (min_phone_s) never binds on phones of 40 ms and more, so these follow the model.
        if (d.espeak_s < 0.040) continue;
        const double product = d.rate * d.stress * d.final * d.tempo * d.random;
        ASSERT_NEAR(d.drawn_s / d.espeak_s, product, 1.5 / (kRate * d.espeak_s)) << "phone " << k << " " << d.phone;
        const double log_ratio = std::log(d.drawn_s / (d.espeak_s * d.rate));
        const bool inner = k > 0 && k + 1 < timing.phones.size();
        switch (d.kind) {
          case sim::PhoneKind::kConsonant: if (!d.phrase_final) consonants.push_back(log_ratio); break;
          case sim::PhoneKind::kPause: if (inner) pauses.push_back(log_ratio); break;
          case sim::PhoneKind::kStressedVowel: (d.phrase_final ? final_stressed : stressed).push_back(log_ratio); break;
          case sim::PhoneKind::kUnstressedVowel: if (!d.phrase_final) unstressed.push_back(log_ratio); break;
        }
      }
    }
  ASSERT_GT(consonants.size(), 1000u);
  ASSERT_GT(pauses.size(), 50u);
  ASSERT_GT(final_stressed.size(), 200u);
  // Per phone and the tempo drift are independent: their log variances add.
  const double consonant_sd = std::hypot(options.phone_sd, options.tempo_sd);
  const double pause_sd = std::hypot(options.pause_sd, options.tempo_sd);
  EXPECT_NEAR(Sd(consonants), consonant_sd, 0.1 * consonant_sd);
  EXPECT_NEAR(Sd(pauses), pause_sd, 0.15 * pause_sd);
  EXPECT_NEAR(Mean(consonants), 0.0, 0.03) << "the log-normal factors are mean-one";
  const double lengthening = std::exp(Mean(final_stressed) - Mean(stressed));
  EXPECT_NEAR(lengthening, 0.5 * (options.final_min + options.final_max), 0.06);
  const double contrast = std::exp(Mean(stressed) - Mean(unstressed));
  EXPECT_NEAR(contrast, options.stressed_vowel / options.unstressed_vowel, 0.08);
  std::printf("log(drawn/espeak/rate) SD: consonants %.3f (model %.3f, n %zu), pauses %.3f (model %.3f, n %zu); "
              "phrase-final × %.3f (n %zu); stressed/unstressed × %.3f\n",
              Sd(consonants), consonant_sd, consonants.size(), Sd(pauses), pause_sd, pauses.size(), lengthening,
              final_stressed.size(), contrast);
}

TEST_F(PhoneTiming, EveryPhraseEndsInOneLengthenedSyllable) {
  std::mt19937_64 rng = Rng(4);
  for (const core::SpokenUtterance& utterance : *utterances_) {
    const sim::PhoneTiming timing = sim::DrawPhoneTiming(utterance, visemes_, 1.0, {}, rng);
    // Between two pauses (or a pause and the end) the lengthened phones are one contiguous run in one word.
    int runs = 0, phrases = 0;
    bool in_run = false, phrase_open = false;
    for (std::size_t k = 0; k <= timing.phones.size(); ++k) {
      const bool pause = k == timing.phones.size() || timing.phones[k].kind == sim::PhoneKind::kPause;
      if (pause) {
        if (phrase_open) ++phrases;
        phrase_open = in_run = false;
        continue;
      }
      phrase_open = true;
      const bool final = timing.phones[k].phrase_final;
      if (final && !in_run) ++runs;
      if (final) {
        EXPECT_GE(timing.phones[k].final, 1.3) << utterance.text << " phone " << k;
      }
      in_run = final;
    }
    EXPECT_EQ(runs, phrases) << utterance.text;
  }
}

TEST_F(PhoneTiming, StretchedAudioFollowsThePhones) {
  const sim::PhoneTimingOptions options;
  std::mt19937_64 rng = Rng(5);
  int pauses = 0, vowels = 0;
  double worst_pause = 0.0, worst_level_db = 0.0, worst_centroid = 0.0, worst_pitch = 0.0;
  for (const core::SpokenUtterance& original : *utterances_) {
    ASSERT_EQ(original.rate_hz, kRate);
    core::SpokenUtterance utterance = original;
    const sim::PhoneTiming timing = sim::DrawPhoneTiming(utterance, visemes_, 1.0, options, rng);
    sim::ApplyPhoneTiming(timing, options, utterance);
    // Lengths: the audio and every phone have the drawn durations, on whole samples.
    double end = 0.0;
    for (std::size_t k = 0; k < utterance.phones.size(); ++k) {
      EXPECT_NEAR(utterance.phones[k].start_s, end, 1e-9);
      end += timing.phones[k].drawn_s;
      EXPECT_NEAR(utterance.phones[k].end_s, end, 1e-9);
    }
    EXPECT_EQ(utterance.audio.size(), static_cast<std::size_t>(std::llround(end * kRate)));
    for (std::size_t w = 0; w < utterance.words.size(); ++w) {
      for (std::size_t k = 0; k < utterance.phones.size(); ++k)
        if (utterance.phones[k].word_index == static_cast<int>(w)) {
          EXPECT_NEAR(utterance.words[w].start_s, utterance.phones[k].start_s, 1e-9) << utterance.words[w].label;
          break;
        }
    }
    const double utterance_rms = Rms(original.audio);
    // Content: the same inner part of each phone before and after (the stretch maps a phone
    // linearly), at least a hop and the search in from its ends on both sides.
    const double margin = 0.5 * options.wsola_window_s + options.wsola_search_s;
    for (std::size_t k = 0; k < utterance.phones.size(); ++k) {
      const sim::PhoneDuration& d = timing.phones[k];
      const double r = d.drawn_s / d.espeak_s, inset = margin / std::min(1.0, r);
      const auto before = Part(original.audio, original.phones[k].start_s + inset, original.phones[k].end_s - inset);
      const auto after =
          Part(utterance.audio, utterance.phones[k].start_s + inset * r, utterance.phones[k].end_s - inset * r);
      // Shorter parts hold too few 20–30 ms analysis frames for a stable spectrum or pitch.
      if (before.size() < 0.06 * kRate || after.size() < 0.06 * kRate) continue;
      if (d.kind == sim::PhoneKind::kPause && Rms(before) < 0.02 * utterance_rms) {
        ++pauses;
        worst_pause = std::max(worst_pause, Rms(after) / utterance_rms);
        EXPECT_LT(Rms(after), 0.03 * utterance_rms) << original.text << " pause " << k;
      }
      if (d.kind == sim::PhoneKind::kStressedVowel || d.kind == sim::PhoneKind::kUnstressedVowel) {
        ++vowels;
        const double level_db = 20 * std::log10(Rms(after) / Rms(before));
        const double centroid = SpectralCentroid(after, kRate) / SpectralCentroid(before, kRate) - 1;
        const double pitch = MedianPitch(after, kRate) / MedianPitch(before, kRate) - 1;
        worst_level_db = std::max(worst_level_db, std::abs(level_db));
        worst_centroid = std::max(worst_centroid, std::abs(centroid));
        worst_pitch = std::max(worst_pitch, std::abs(pitch));
        EXPECT_LT(std::abs(level_db), 2.0) << original.text << " vowel " << k << " " << d.phone << " ×" << r;
        EXPECT_LT(std::abs(centroid), 0.05) << original.text << " vowel " << k << " " << d.phone << " ×" << r;
        EXPECT_LT(std::abs(pitch), 0.04) << original.text << " vowel " << k << " " << d.phone << " ×" << r;
      }
    }
  }
  EXPECT_GE(pauses, 5);
  EXPECT_GE(vowels, 50);
  std::printf("%d pauses: worst RMS %.4f of the utterance's; %d vowels: worst level %.2f dB, centroid %.1f %%, "
              "pitch %.1f %%\n",
              pauses, worst_pause, vowels, worst_level_db, 100 * worst_centroid, 100 * worst_pitch);
}

TEST(PhoneTimingOptions, EveryFieldHasAFlagAndBadValuesAreNamed) {
  const auto& table = sim::PhoneTimingOptionTable();
  EXPECT_EQ(table.rows().size(), 12u);
  for (const auto& row : table.rows()) EXPECT_FALSE(row.flag.empty()) << row.name;
  sim::PhoneTimingOptions options;
  options.final_max = 1.2;
  try {
    options.Check();
    ADD_FAILURE() << "no error for final_max < final_min";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("phone_timing.final_max = 1.2 must be in [final_min, 3]"), std::string::npos)
        << error.what();
  }
  options = {};
  options.phone_sd = -0.1;
  EXPECT_THROW(options.Check(), OptionsError);
}

}  // namespace
}  // namespace facecap::test

#include "core/speech/espeak_frontend.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/speech/prompts.h"
#include "core/speech/viseme_map.h"
#include "tests/test_support.h"

namespace facecap::core {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Phones without the pause segments.
std::vector<std::string> SpokenPhones(const SpokenUtterance& utterance) {
  std::vector<std::string> phones;
  for (const SpokenPhone& phone : utterance.phones) {
    if (phone.phone != "_") phones.push_back(phone.phone);
  }
  return phones;
}

// The invariants every utterance keeps: contiguous cover of the audio, positive durations, words
// in range, boundaries on whole samples.
void ExpectWellFormed(const SpokenUtterance& utterance) {
  ASSERT_FALSE(utterance.phones.empty());
  ASSERT_DOUBLE_EQ(utterance.rate_hz, 22050.0);
  EXPECT_EQ(utterance.phones.front().start_s, 0.0);
  const double duration = static_cast<double>(utterance.audio.size()) / utterance.rate_hz;
  EXPECT_NEAR(utterance.phones.back().end_s, duration, 1.0 / utterance.rate_hz);
  double total = 0;
  for (std::size_t i = 0; i < utterance.phones.size(); ++i) {
    const SpokenPhone& phone = utterance.phones[i];
    EXPECT_GT(phone.end_s, phone.start_s) << phone.phone << " at " << i;
    if (i > 0) {
      EXPECT_EQ(phone.start_s, utterance.phones[i - 1].end_s) << "gap before phone " << i;
    }
    const double at_sample = phone.start_s * utterance.rate_hz;
    EXPECT_NEAR(at_sample, std::round(at_sample), 1e-6);
    EXPECT_LT(phone.word_index, static_cast<int>(utterance.words.size()));
    EXPECT_EQ(phone.phone == "_", phone.word_index < 0) << phone.phone;
    if (i > 0 && phone.phone == "_") {
      EXPECT_NE(utterance.phones[i - 1].phone, "_") << "unmerged pauses";
    }
    total += phone.end_s - phone.start_s;
  }
  EXPECT_NEAR(total, duration, 1.0 / utterance.rate_hz);
  for (const float sample : utterance.audio) {
    ASSERT_GE(sample, -1.0f);
    ASSERT_LT(sample, 1.0f);
  }
}

// F0 of audio[begin, end) by YIN (de Cheveigné & Kawahara 2002): the first dip of the cumulative-
// mean-normalised difference function below 0.15, which unlike the raw autocorrelation maximum
// does not jump to formant-driven sub-periods.
double EstimateF0(const std::vector<float>& audio, std::size_t begin, std::size_t end, double rate) {
  const auto max_lag = static_cast<std::size_t>(rate / 60.0);
  const auto min_lag = static_cast<std::size_t>(rate / 500.0);
  if (end <= begin + 2 * max_lag) return 0.0;
  const std::size_t window = end - begin - max_lag;
  std::vector<double> d(max_lag + 1, 0.0);
  for (std::size_t lag = 1; lag <= max_lag; ++lag) {
    for (std::size_t i = begin; i < begin + window; ++i) {
      const double diff = audio[i] - audio[i + lag];
      d[lag] += diff * diff;
    }
  }
  double running = 0;
  std::vector<double> normalised(max_lag + 1, 1.0);
  for (std::size_t lag = 1; lag <= max_lag; ++lag) {
    running += d[lag];
    normalised[lag] = running > 0 ? d[lag] * static_cast<double>(lag) / running : 1.0;
  }
  std::size_t best = min_lag;
  for (std::size_t lag = min_lag; lag <= max_lag; ++lag) {
    if (normalised[lag] < 0.15) {
      while (lag + 1 <= max_lag && normalised[lag + 1] < normalised[lag]) ++lag;
      return rate / static_cast<double>(lag);
    }
    if (normalised[lag] < normalised[best]) best = lag;
  }
  return rate / static_cast<double>(best);
}

// F0 in the middle half of the first phone named `vowel`.
double VowelF0(const SpokenUtterance& utterance, const std::string& vowel) {
  for (const SpokenPhone& phone : utterance.phones) {
    if (phone.phone != vowel) continue;
    const double quarter = (phone.end_s - phone.start_s) / 4;
    return EstimateF0(utterance.audio, static_cast<std::size_t>((phone.start_s + quarter) * utterance.rate_hz),
                      static_cast<std::size_t>((phone.end_s - quarter) * utterance.rate_hz), utterance.rate_hz);
  }
  ADD_FAILURE() << "no vowel " << vowel;
  return 0;
}

class EspeakFrontEndTest : public ::testing::Test {
 protected:
  EspeakFrontEnd front_end_;
  SpeechOptions options_;
};

TEST_F(EspeakFrontEndTest, HejGivesHVowelJAndCoversTheAudio) {
  const SpokenUtterance utterance = front_end_.Speak("hej", options_);
  ExpectWellFormed(utterance);
  EXPECT_THAT(SpokenPhones(utterance), ElementsAre("h", "E", "j"));
  EXPECT_EQ(utterance.phones.front().phone, "_");  // espeak starts speaking ~11 ms in
  EXPECT_GT(utterance.duration_s(), 0.2);
  EXPECT_LT(utterance.duration_s(), 1.0);
  ASSERT_EQ(utterance.words.size(), 1u);
  EXPECT_EQ(utterance.words[0].label, "hej");
  EXPECT_EQ(utterance.text, "hej");
}

TEST_F(EspeakFrontEndTest, FasterRateGivesShorterUtterance) {
  const std::string text = "Vi åkte tåg genom skogen till den lilla staden.";
  options_.words_per_minute = 120;
  const SpokenUtterance slow = front_end_.Speak(text, options_);
  options_.words_per_minute = 240;
  const SpokenUtterance fast = front_end_.Speak(text, options_);
  ExpectWellFormed(slow);
  ExpectWellFormed(fast);
  const double ratio = fast.duration_s() / slow.duration_s();
  EXPECT_GT(ratio, 0.35);
  EXPECT_LT(ratio, 0.8);
  EXPECT_EQ(SpokenPhones(slow), SpokenPhones(fast));
}

TEST_F(EspeakFrontEndTest, HigherPitchRaisesTheFundamental) {
  options_.pitch = 15;
  const SpokenUtterance low = front_end_.Speak("hej", options_);
  options_.pitch = 85;
  const SpokenUtterance high = front_end_.Speak("hej", options_);
  const double f0_low = VowelF0(low, "E");
  const double f0_high = VowelF0(high, "E");
  EXPECT_GT(f0_low, 60);
  EXPECT_LT(f0_high, 500);
  EXPECT_GT(f0_high, 1.2 * f0_low) << "F0 " << f0_low << " Hz → " << f0_high << " Hz";
  std::printf("F0 of \"hej\" /E/: pitch 15 → %.1f Hz, pitch 85 → %.1f Hz\n", f0_low, f0_high);
}

TEST_F(EspeakFrontEndTest, WordIntervalsFollowTheTextWithUtf8Intact) {
  const SpokenUtterance utterance = front_end_.Speak("Björnen sov på bordet, och barnen åt.", options_);
  ExpectWellFormed(utterance);
  std::vector<std::string> labels;
  for (const Interval& word : utterance.words) labels.push_back(word.label);
  EXPECT_THAT(labels, ElementsAre("Björnen", "sov", "på", "bordet", "och", "barnen", "åt"));
  for (std::size_t w = 0; w < utterance.words.size(); ++w) {
    const Interval& word = utterance.words[w];
    EXPECT_GT(word.end_s, word.start_s) << word.label;
    if (w > 0) {
      EXPECT_GE(word.start_s, utterance.words[w - 1].end_s) << word.label;
    }
    for (const SpokenPhone& phone : utterance.phones) {
      if (phone.word_index != static_cast<int>(w)) continue;
      EXPECT_GE(phone.start_s, word.start_s);
      EXPECT_LE(phone.end_s, word.end_s);
    }
  }
  // The comma makes a pause between "bordet" and "och".
  const auto pause = std::find_if(utterance.phones.begin(), utterance.phones.end(), [&](const SpokenPhone& p) {
    return p.phone == "_" && p.start_s >= utterance.words[3].end_s && p.end_s <= utterance.words[4].start_s;
  });
  EXPECT_NE(pause, utterance.phones.end());
}

TEST_F(EspeakFrontEndTest, RetroflexMerging) {
  const SpokenUtterance bord = front_end_.Speak("bord", options_);
  ExpectWellFormed(bord);
  EXPECT_THAT(SpokenPhones(bord), ElementsAre("b", "u:", "rd"));
  // Rule 2 spreads retroflexion: espeak's "s." is written rs, the t after it becomes rt.
  EXPECT_THAT(SpokenPhones(front_end_.Speak("först", options_)), ElementsAre("f", "W", "rs", "rt"));
  EXPECT_THAT(SpokenPhones(front_end_.Speak("Karlstad", options_)),
              ElementsAre("k", "a", "rl", "rs", "rt", "a", "d"));
}

TEST_F(EspeakFrontEndTest, RetroflexSandhiAcrossWordsIsOptional) {
  const SpokenUtterance merged = front_end_.Speak("har tänkt", options_);
  ExpectWellFormed(merged);
  EXPECT_THAT(SpokenPhones(merged), ElementsAre("h", "A:", "rt", "E", "N", "k", "t"));
  ASSERT_EQ(merged.words.size(), 2u);
  const auto rt = std::find_if(merged.phones.begin(), merged.phones.end(), [](const auto& p) { return p.phone == "rt"; });
  EXPECT_EQ(rt->word_index, 1);  // the dental's word; "har" keeps h A:
  EXPECT_EQ(merged.words[0].end_s, rt->start_s);
  EXPECT_EQ(merged.words[1].start_s, rt->start_s);

  options_.retroflex_across_words = false;
  const SpokenUtterance kept = front_end_.Speak("har tänkt", options_);
  EXPECT_THAT(SpokenPhones(kept), ElementsAre("h", "A:", "R", "t", "E", "N", "k", "t"));
}

TEST_F(EspeakFrontEndTest, EveryPromptPhoneMapsToAViseme) {
  const VisemeMap map = VisemeMap::Default();
  const std::vector<Prompt> prompts = DefaultPrompts();
  ASSERT_GE(prompts.size(), 75u);
  std::map<std::string, int> inventory;
  for (const Prompt& prompt : prompts) {
    const SpokenUtterance utterance = front_end_.Speak(prompt.text, options_);
    ExpectWellFormed(utterance);
    std::vector<std::string> phones;
    for (const SpokenPhone& phone : utterance.phones) {
      phones.push_back(phone.phone);
      ++inventory[phone.phone];
    }
    EXPECT_THAT(map.UnknownPhones(PhoneSet::kEspeakSwedish, phones), ::testing::IsEmpty()) << prompt.id;
    // Every written word is spoken (none of the prompts has digits or abbreviations).
    std::size_t words = 0;
    for (std::size_t i = 0; i < prompt.text.size(); ++i) words += prompt.text[i] == ' ';
    EXPECT_EQ(utterance.words.size(), words + 1) << prompt.id;
  }
  std::string seen;
  for (const auto& [phone, count] : inventory) seen += phone + ":" + std::to_string(count) + " ";
  std::printf("espeak-ng phone inventory over %zu prompts: %s\n", prompts.size(), seen.c_str());
  // The prompts exercise the sounds the viseme classes exist for.
  for (const char* phone : {"sx", "S;", "rt", "rd", "rn", "rs", "rl", "y:", "u-", "8", "Y:", "W", "E:", "o:", "A:"}) {
    EXPECT_TRUE(inventory.count(phone)) << "no prompt produces " << phone;
  }
}

TEST_F(EspeakFrontEndTest, MissingVoiceThrowsNamingIt) {
  options_.voice = "xx-nonexistent";
  try {
    front_end_.Speak("hej", options_);
    FAIL() << "expected Error";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr("espeak-ng has no voice \"xx-nonexistent\""));
  }
  // The engine stays usable with a good voice afterwards.
  options_.voice = "sv";
  EXPECT_THAT(SpokenPhones(front_end_.Speak("hej", options_)), ElementsAre("h", "E", "j"));
}

TEST_F(EspeakFrontEndTest, BadOptionsAndTextAreRejected) {
  SpeechOptions bad = options_;
  bad.pitch = 150;
  EXPECT_THROW(front_end_.Speak("hej", bad), OptionsError);
  bad = options_;
  bad.words_per_minute = 20;
  try {
    front_end_.Speak("hej", bad);
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& error) {
    EXPECT_THAT(error.what(), HasSubstr("words_per_minute = 20"));
  }
  EXPECT_THROW(front_end_.Speak("h\xC3(j", options_), Error);
}

TEST_F(EspeakFrontEndTest, EmptyTextIsSilence) {
  const SpokenUtterance utterance = front_end_.Speak("", options_);
  EXPECT_TRUE(utterance.words.empty());
  for (const SpokenPhone& phone : utterance.phones) EXPECT_EQ(phone.phone, "_");
  if (!utterance.audio.empty()) ExpectWellFormed(utterance);
}

TEST_F(EspeakFrontEndTest, DeterministicForSameTextAndOptions) {
  options_.pitch = 60;
  options_.word_gap_10ms = 5;
  const std::string text = "Sju sjömän sjöng glada visor på däck.";
  const SpokenUtterance a = front_end_.Speak(text, options_);
  // espeak-ng carries synthesis state between utterances; something else said in between must not
  // change the result.
  front_end_.Speak("Något helt annat, och sedan kort", options_);
  const SpokenUtterance b = EspeakFrontEnd().Speak(text, options_);
  EXPECT_EQ(a.audio, b.audio);
  ASSERT_EQ(a.phones.size(), b.phones.size());
  for (std::size_t i = 0; i < a.phones.size(); ++i) {
    EXPECT_EQ(a.phones[i].phone, b.phones[i].phone);
    EXPECT_EQ(a.phones[i].start_s, b.phones[i].start_s);
    EXPECT_EQ(a.phones[i].end_s, b.phones[i].end_s);
    EXPECT_EQ(a.phones[i].word_index, b.phones[i].word_index);
  }
  EXPECT_THAT(SpokenPhones(a), ::testing::Contains("sx"));
}

TEST_F(EspeakFrontEndTest, ConcurrentCallersGetTheSameResultsAsSequentialOnes) {
  const std::vector<std::string> texts = {"Tjugo barn väntade på skolbussen vid kyrkan.", "Snön smälte när våren äntligen kom."};
  std::vector<SpokenUtterance> sequential;
  for (const std::string& text : texts) sequential.push_back(front_end_.Speak(text, options_));
  std::vector<SpokenUtterance> parallel(texts.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    threads.emplace_back([&, i] { parallel[i] = EspeakFrontEnd().Speak(texts[i], options_); });
  }
  for (std::thread& thread : threads) thread.join();
  for (std::size_t i = 0; i < texts.size(); ++i) {
    EXPECT_EQ(parallel[i].audio, sequential[i].audio) << texts[i];
    EXPECT_EQ(SpokenPhones(parallel[i]), SpokenPhones(sequential[i])) << texts[i];
  }
}

TEST_F(EspeakFrontEndTest, WordGapLengthensTheUtterance) {
  const std::string text = "Min bror har köpt en ny röd bil.";
  const double plain = front_end_.Speak(text, options_).duration_s();
  options_.word_gap_10ms = 20;  // 200 ms between each of 8 words
  const double gapped = front_end_.Speak(text, options_).duration_s();
  EXPECT_GT(gapped - plain, 0.7);
}

// The engine initialises once per process, so this runs in a fresh re-executed process
// ("threadsafe" death-test style) pointed at an empty espeak-ng data folder.
TEST(EspeakFrontEndMissingDataTest, ConstructorSaysWhatToInstall) {
  ::testing::FLAGS_gtest_death_test_style = "threadsafe";
  EXPECT_EXIT(
      {
        const test::TempDir empty;
        setenv("ESPEAK_DATA_PATH", empty.path().c_str(), 1);
        try {
          EspeakFrontEnd front_end;
        } catch (const Error& error) {
          std::fprintf(stderr, "caught: %s\n", error.what());
          std::_Exit(7);
        }
        std::_Exit(0);
      },
      ::testing::ExitedWithCode(7), "caught: espeak-ng .*install espeak-ng-data or set ESPEAK_DATA_PATH");
}

}  // namespace
}  // namespace facecap::core

// The label editor's spectrogram and intensity: exact values on tones, Parseval, the edges, bad
// options, and Praat itself as the peer (its "To Intensity" and "To Spectrogram" on the same WAV).
#include "core/speech/acoustics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/audio_track.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "tests/praat_support.h"
#include "tests/test_support.h"

namespace facecap {
namespace {

using core::IntensityAt;
using core::SpectraAt;

std::vector<std::int16_t> Tone(double rate_hz, double seconds, double frequency_hz, double amplitude) {
  std::vector<std::int16_t> pcm(static_cast<std::size_t>(std::llround(rate_hz * seconds)));
  for (std::size_t i = 0; i < pcm.size(); ++i)
    pcm[i] = static_cast<std::int16_t>(
        std::lround(32768.0 * amplitude * std::sin(2.0 * std::numbers::pi * frequency_hz * i / rate_hz)));
  return pcm;
}

double ExpectedDb(double rms_pa) { return 20.0 * std::log10(rms_pa / 2e-5); }

TEST(Intensity, ASineReadsItsRmsInDecibelsRePraatsReference) {
  const auto pcm = Tone(16000, 1.0, 440.0, 0.5);
  const std::vector<double> times = {0.2, 0.5, 0.8};
  const std::vector<float> db = IntensityAt(pcm, 16000, 0.0, times);
  for (float value : db) EXPECT_NEAR(value, ExpectedDb(0.5 / std::sqrt(2.0)), 0.02);  // 84.95 dB
  EXPECT_NEAR(ExpectedDb(1.0), 93.98, 0.01);  // the header's 1 Pa RMS figure
}

TEST(Intensity, FollowsTheTakeTimeOfTheFirstSampleAndIsUndefinedAtTheEdges) {
  // Silence for the first second of the sound, then a tone; the sound starts at take time −0.5 s.
  auto pcm = Tone(16000, 2.0, 300.0, 0.1);
  std::fill(pcm.begin(), pcm.begin() + 16000, std::int16_t{0});
  const std::vector<double> times = {0.0, 0.9, 0.5, 1.2, 1.49, -0.49, NAN};
  const std::vector<float> db = IntensityAt(pcm, 16000, -0.5, times);
  const double tone = ExpectedDb(0.1 / std::sqrt(2.0));
  EXPECT_LT(db[0], 0.0f);  // sound time 0.5 s: silence
  EXPECT_NEAR(db[1], tone, 0.05);
  EXPECT_NEAR(db[3], tone, 0.05);
  // At the onset the symmetric window holds half tone, half silence: half the power.
  EXPECT_NEAR(db[2], tone - 10.0 * std::log10(2.0), 0.3);
  EXPECT_TRUE(std::isnan(db[4]));  // the 64 ms window leaves the sound
  EXPECT_TRUE(std::isnan(db[5]));
  EXPECT_TRUE(std::isnan(db[6]));
}

TEST(Spectrogram, ATonePeaksAtItsFrequencyAndItsPowerIsTheSignalsMeanSquare) {
  for (double frequency : {1000.0, 3150.0}) {
    const auto pcm = Tone(16000, 0.5, frequency, 0.5);
    const std::vector<double> times = {0.1, 0.25};
    const core::Spectra spectra = SpectraAt(pcm, 16000, 0.0, times);
    ASSERT_GT(spectra.bins, 0);
    EXPECT_LE(spectra.bin_hz, 25.0);
    EXPECT_NEAR((spectra.bins - 1) * spectra.bin_hz, 5000.0, spectra.bin_hz);
    for (std::size_t t = 0; t < times.size(); ++t) {
      int peak = 0;
      double power = 0.0;
      for (int k = 0; k < spectra.bins; ++k) {
        if (spectra.At(t, k) > spectra.At(t, peak)) peak = k;
        power += std::pow(10.0, spectra.At(t, k) / 10.0) * 4e-10 * spectra.bin_hz;  // Pa²/Hz × Hz
      }
      EXPECT_NEAR(peak * spectra.bin_hz, frequency, spectra.bin_hz) << frequency;
      EXPECT_NEAR(power, 0.125, 0.125 * 0.02) << frequency;  // Parseval: A²/2
      // 1 kHz away from the tone the Gaussian window leaves nothing a 50 dB display shows.
      const int away = static_cast<int>(std::lround((frequency > 2000 ? frequency - 1000 : frequency + 1000) / spectra.bin_hz));
      EXPECT_LT(spectra.At(t, away), spectra.At(t, peak) - 50.0f);
    }
  }
}

TEST(Spectrogram, TimesOutsideTheSoundAreUndefinedAndTheEdgesStayDefined) {
  const auto pcm = Tone(16000, 0.5, 1000.0, 0.5);
  const std::vector<double> times = {-0.01, 0.0, 0.5, 0.51};
  const core::Spectra spectra = SpectraAt(pcm, 16000, 0.0, times);
  EXPECT_TRUE(std::isnan(spectra.At(0, 0)));
  EXPECT_FALSE(std::isnan(spectra.At(1, 0)));
  EXPECT_FALSE(std::isnan(spectra.At(2, 0)));
  EXPECT_TRUE(std::isnan(spectra.At(3, 0)));
}

TEST(Acoustics, BadOptionsAreRefusedByName) {
  const auto pcm = Tone(16000, 0.1, 1000.0, 0.5);
  const std::vector<double> times = {0.05};
  core::SpectrogramOptions spectrogram;
  spectrogram.window_length_s = 0;
  EXPECT_THROW(SpectraAt(pcm, 16000, 0.0, times, spectrogram), OptionsError);
  core::IntensityOptions intensity;
  intensity.pitch_floor_hz = 0.5;
  try {
    IntensityAt(pcm, 16000, 0.0, times, intensity);
    FAIL() << "accepted a pitch floor of 0.5 Hz";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("pitch_floor_hz"), std::string::npos) << e.what();
  }
  EXPECT_THROW(IntensityAt(pcm, 0.0, 0.0, times), OptionsError);
}

// ---------------------------------------------------------------------------------------------
// Praat as the peer: the same WAV through Praat's own analyses.

// A speech-like test sound: two vowel-like harmonic complexes with an amplitude envelope, a gap of
// silence and seeded noise (a fricative), 16 kHz.
std::vector<std::int16_t> SpeechLikeSound() {
  const double rate = 16000;
  std::vector<std::int16_t> pcm(static_cast<std::size_t>(rate * 1.2));
  std::mt19937 random(20261221);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (std::size_t i = 0; i < pcm.size(); ++i) {
    const double t = i / rate;
    double x = 0.0;
    if (t < 0.45) {
      const double envelope = std::sin(std::numbers::pi * t / 0.45);
      for (int h = 1; h <= 12; ++h) x += envelope * 0.25 / h * std::sin(2 * std::numbers::pi * 120.0 * h * t);
    } else if (t >= 0.55 && t < 0.8) {
      x = noise(random);
    } else if (t >= 0.8) {
      for (int h = 1; h <= 8; ++h) x += 0.12 * std::sin(2 * std::numbers::pi * 180.0 * h * t + h);
    }
    pcm[i] = static_cast<std::int16_t>(std::lround(std::clamp(x, -0.99, 0.99) * 32767.0));
  }
  return pcm;
}

TEST(AcousticsPraatPeer, IntensityAndSpectrogramEqualPraatsOnTheSameSound) {
  if (!test::PraatOnPath()) GTEST_SKIP() << "praat is not on PATH (./run.sh setup installs it)";
  const test::TempDir dir;
  const std::vector<std::int16_t> pcm = SpeechLikeSound();
  core::AudioTrack track(1, static_cast<std::int64_t>(pcm.size()), 16000);
  for (std::size_t i = 0; i < pcm.size(); ++i) track.samples(static_cast<Eigen::Index>(i), 0) = pcm[i] / 32768.0f;
  const auto wav = dir.path() / "sound.wav";
  io::WriteAudio(track, wav);
  const auto script = dir.path() / "analyse.praat";
  {
    std::FILE* f = std::fopen(script.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(R"(form Analyse
    sentence path
endform
sound = Read from file: path$
intensity = To Intensity: 100, 0, "yes"
n = Get number of frames
writeInfoLine: "intensity ", n
for i to n
    t = Get time from frame number: i
    v = Get value in frame: i
    appendInfoLine: fixed$ (t, 6), " ", fixed$ (v, 4)
endfor
selectObject: sound
spectrogram = To Spectrogram: 0.005, 5000, 0.002, 20, "Gaussian"
for k to 12
    t = 0.05 + 0.1 * (k - 1)
    for j to 4
        f = 250 + 1000 * (j - 1)
        p = Get power at: t, f
        appendInfoLine: "power ", fixed$ (t, 6), " ", f, " ", p
    endfor
endfor
)", f);
    std::fclose(f);
  }
  std::istringstream report(test::RunCommand("praat --run " + test::Quote(script) + " " + test::Quote(wav)).second);
  std::string word;
  int frames = 0;
  report >> word >> frames;
  ASSERT_EQ(word, "intensity") << report.str();
  ASSERT_GT(frames, 100);
  std::vector<double> times;
  std::vector<double> praat_db;
  for (int i = 0; i < frames; ++i) {
    double t = 0, v = 0;
    std::string value;
    report >> t >> value;
    if (value == "--undefined--") continue;
    v = std::stod(value);
    times.push_back(t);
    praat_db.push_back(v);
  }
  const std::vector<float> ours = IntensityAt(pcm, 16000, 0.0, times);
  std::vector<double> differences_db;
  for (std::size_t i = 0; i < times.size(); ++i)
    if (!std::isnan(ours[i]) && praat_db[i] >= 20.0) differences_db.push_back(std::abs(ours[i] - praat_db[i]));
  std::sort(differences_db.begin(), differences_db.end());
  ASSERT_GT(differences_db.size(), 100u);
  const double median = differences_db[differences_db.size() / 2];
  const double p95 = differences_db[differences_db.size() * 95 / 100];
  std::printf("intensity: %zu frames compared with Praat: difference median %.4f dB, 95th percentile %.4f dB, worst %.2f dB\n",
              differences_db.size(), median, p95, differences_db.back());
  // Equal where the sound is steady; the few frames whose window straddles a step from silence to
  // sound differ by more (Praat places and weights its window edges slightly differently).
  EXPECT_LT(median, 0.01);
  EXPECT_LT(p95, 0.2);

  // The spectrogram at (t, f) where the sound has energy. Praat's "Get power at" averages its FFT
  // bins over 20 Hz bands and scales by its own constant; what a display shows is the pattern, so
  // the comparison is of the differences from the mean offset, which must be small.
  std::vector<double> differences;
  while (report >> word) {
    if (word != "power") continue;
    double t = 0, f = 0;
    std::string value;
    report >> t >> f >> value;
    const double praat_db_value = 10.0 * std::log10(std::max(std::stod(value), 1e-30) / 4e-10);
    const std::vector<double> at = {t};
    const core::Spectra spectra = SpectraAt(pcm, 16000, 0.0, at);
    const double ours_db = spectra.At(0, static_cast<int>(std::lround(f / spectra.bin_hz)));
    if (ours_db < 10.0) continue;  // silence, or far down between harmonics
    differences.push_back(ours_db - praat_db_value);
  }
  ASSERT_GT(differences.size(), 20u);
  double offset = 0.0;
  for (double d : differences) offset += d / differences.size();
  int close = 0;
  double spread = 0.0;
  for (double d : differences) {
    close += std::abs(d - offset) < 3.0;
    spread = std::max(spread, std::abs(d - offset));
  }
  std::printf("spectrogram: %zu (t, f) points with energy; offset from Praat %.2f dB; %d within 3 dB of it, worst %.2f dB\n",
              differences.size(), offset, close, spread);
  EXPECT_GE(close, static_cast<int>(differences.size() * 8 / 10));
}

}  // namespace
}  // namespace facecap

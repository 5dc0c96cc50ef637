// The simulated audio recorder: one sync pulse per captured frame at the declared offset and
// drift, SMPTE LTC that decodes to the take's timecode, speech where the phones say, and aligner
// labels in the audio file's own time.
#include <ltc.h>

#include <cmath>

#include <gtest/gtest.h>

#include "core/io/audio_file.h"
#include "core/io/textgrid.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;

// Rising edges of the (AC-coupled, noisy) sync channel: crossings of a threshold halfway between
// the local baseline and the pulse top, with sub-sample interpolation.
std::vector<double> RisingEdges(const std::vector<float>& channel, double rate, double threshold) {
  std::vector<double> edges;
  for (std::size_t i = 1; i < channel.size(); ++i)
    if (channel[i - 1] < threshold && channel[i] >= threshold) {
      const double frac = (threshold - channel[i - 1]) / (channel[i] - channel[i - 1]);
      edges.push_back((static_cast<double>(i - 1) + frac) / rate);
    }
  return edges;
}

TEST(SimulatedAudio, OnePulsePerFrameAtTheDeclaredOffsetAndDrift) {
  TempDir dir;
  auto options = SmallSession(dir / "s", 2, {Emotion::kNeutral, Emotion::kSad}, Seed());
  options.max_drift_ppm = 200;  // exaggerated so the drift is measurable in a short session
  sim::Simulate(options);
  const core::AudioTrack audio = io::ReadAudio(dir / "s" / "audio" / "session.wav");
  EXPECT_EQ(audio.channel_count(), 2);
  EXPECT_EQ(audio.rate_hz, 48000);
  const std::vector<double> edges = RisingEdges(audio.Channel(1), audio.rate_hz, 0.12);
  std::size_t expected = 0;
  double worst = 0;
  for (const auto& entry : fs::directory_iterator(dir / "s" / "takes")) {
    const std::string id = entry.path().filename().string();
    const auto take = ReadJson(entry.path() / "take.json");
    const auto sync = ReadJson(dir / "s" / "truth" / id / "sync.json");
    const auto frames = take["frames"].get<std::size_t>();
    expected += frames;
    const double offset = sync["offset_s"], drift = sync["drift_ppm"];
    EXPECT_LE(std::abs(drift), 200.0);
    // Every frame's edge is there, at offset + k/rate·(1 + drift).
    for (std::size_t k = 0; k < frames; ++k) {
      const double t = offset + static_cast<double>(k) / 60.0 * (1 + 1e-6 * drift);
      const auto nearest = std::lower_bound(edges.begin(), edges.end(), t - 0.002);
      ASSERT_NE(nearest, edges.end()) << id << " frame " << k;
      worst = std::max(worst, std::abs(*nearest - t));
    }
  }
  EXPECT_EQ(edges.size(), expected);
  // The recorder's 8 kHz band limit delays the edge by ~20 µs; noise adds a few µs.
  EXPECT_LT(worst, 100e-6);
}

TEST(SimulatedAudio, LtcDecodesToTheTakesTimecode) {
  TempDir dir;
  auto options = SmallSession(dir / "s", 1, {Emotion::kHappy, Emotion::kAngry}, Seed());
  options.sync = sim::SyncMode::kLtc;
  options.audio = sim::AudioMode::kPerTake;
  sim::Simulate(options);
  for (const char* id : {"s001-happy-1", "s001-angry-1"}) {
    const auto take = ReadJson(dir / "s" / "takes" / id / "take.json");
    const auto sync = ReadJson(dir / "s" / "truth" / id / "sync.json");
    EXPECT_EQ(take["audio_file"], std::string("audio/") + id + ".wav");
    const core::AudioTrack audio = io::ReadAudio(dir / "s" / take["audio_file"].get<std::string>());
    std::vector<float> channel = audio.Channel(1);
    LTCDecoder* decoder = ltc_decoder_create(1600, 32);
    bool found = false;
    const double offset = sync["offset_s"];
    // Feed in blocks and drain after each: the decoder's queue holds only 32 frames.
    constexpr std::size_t kBlock = 4800;
    for (std::size_t at = 0; at < channel.size(); at += kBlock) {
      ltc_decoder_write_float(decoder, channel.data() + at, std::min(kBlock, channel.size() - at),
                              static_cast<ltc_off_t>(at));
      LTCFrameExt frame;
      while (ltc_decoder_read(decoder, &frame)) {
        SMPTETimecode stime;
        ltc_frame_to_time(&stime, &frame.ltc, 0);
        const double start_s = static_cast<double>(frame.off_start) / audio.rate_hz;
        // The LTC frame that starts at the take's first frame carries the take's timecode.
        if (std::abs(start_s - offset) < 2.0 / audio.rate_hz + 1e-3) {
          char text[16];
          std::snprintf(text, sizeof text, "%02d:%02d:%02d:%02d", stime.hours, stime.mins, stime.secs, stime.frame);
          EXPECT_EQ(std::string(text), take["timecode"].get<std::string>()) << id;
          found = true;
        }
      }
    }
    ltc_decoder_free(decoder);
    EXPECT_TRUE(found) << id << ": no LTC frame starts at the take's first frame (" << offset << " s)";
  }
}

TEST(SimulatedAudio, AlignerLabelsAreInAudioTimeAndSpeechIsWhereTheySay) {
  TempDir dir;
  auto options = SmallSession(dir / "s", 2, {Emotion::kNeutral}, Seed());
  sim::Simulate(options);
  const core::Annotation aligned = io::ReadTextGrid(dir / "s" / "labels" / "session.TextGrid");
  const core::LabelTier* phones = aligned.FindTier("phones");
  ASSERT_NE(phones, nullptr);
  ASSERT_NE(aligned.FindTier("words"), nullptr);
  const core::AudioTrack audio = io::ReadAudio(dir / "s" / "audio" / "session.wav");
  const std::vector<float> speech = audio.Channel(0);
  for (const char* id : {"s001-neutral-1", "s002-neutral-1"}) {
    const auto sync = ReadJson(dir / "s" / "truth" / id / "sync.json");
    const core::Annotation truth = io::ReadTextGrid(dir / "s" / "truth" / id / "phones.TextGrid");
    const double offset = sync["offset_s"], scale = 1 + 1e-6 * sync["drift_ppm"].get<double>();
    // Each truth boundary maps to an aligner boundary within the aligner's ±8 ms error.
    int matched = 0;
    for (const auto& interval : truth.FindTier("phones")->intervals) {
      if (interval.label == "_") continue;
      const double audio_start = offset + interval.start_s * scale;
      double best = 1e9;
      for (const auto& a : phones->intervals) best = std::min(best, std::abs(a.start_s - audio_start));
      EXPECT_LT(best, 0.0085) << id << " " << interval.label;
      ++matched;
    }
    EXPECT_GT(matched, 10);
    // Speech energy: loud inside the utterance, room noise in the pre-roll.
    auto rms = [&](double from, double to) {
      double sum = 0;
      int n = 0;
      for (auto i = static_cast<std::size_t>(from * audio.rate_hz); i < static_cast<std::size_t>(to * audio.rate_hz); ++i) {
        sum += speech[i] * speech[i];
        ++n;
      }
      return std::sqrt(sum / n);
    };
    const auto& intervals = truth.FindTier("phones")->intervals;
    EXPECT_LT(rms(offset, offset + 0.45), 0.002) << id;
    EXPECT_GT(rms(offset + 0.5 * scale, offset + intervals[intervals.size() - 2].end_s * scale), 0.02) << id;
  }
}

}  // namespace
}  // namespace facecap::test

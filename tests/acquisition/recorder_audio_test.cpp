// Audio beside the markers in the recorder: AUDI journal records round trip bit for bit and a
// damaged one ends the read cleanly; a take's recording.wav holds the blocks at their sample
// counters (lost samples as silence of the right length, a wild counter jump bounded); take.json
// names the recording and where frame 0 lies in it by the host clock.
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "acquisition/recorder/journal.h"
#include "acquisition/recorder/recorder.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "core/take_info.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;
constexpr int kRate = 48000;
constexpr int kBlock = 480;  // 10 ms
constexpr std::int64_t kT0 = 5'000'000'000;  // host time of audio sample 0 (ns)

StreamDescription Description() {
  StreamDescription d;
  d.rate_hz = 100.0;
  d.marker_names = {"A", "B"};
  return d;
}

JournalAudio Audio(int channels = 2) {
  JournalAudio audio;
  audio.format.rate_hz = kRate;
  audio.format.channels = channels;
  audio.source = "pulse://test.monitor";
  return audio;
}

// Block `k` of a seeded stream: samples from the seed alone, placed at k × kBlock (+ `skip`).
AudioBlock Block(std::mt19937_64& rng, std::uint64_t first_sample, int channels = 2) {
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  AudioBlock block;
  block.first_sample = first_sample;
  block.host_ns = kT0 + static_cast<std::int64_t>(static_cast<double>(first_sample) * 1e9 / kRate);
  block.channels = channels;
  block.samples.resize(static_cast<std::size_t>(kBlock * channels));
  for (float& v : block.samples) v = value(rng);
  return block;
}

Frame FrameAt(std::uint32_t n, std::int64_t received_ns) {
  Frame f;
  f.frame_number = n;
  f.timestamp_us = static_cast<std::int64_t>(n) * 10'000;
  f.received_ns = received_ns;
  f.positions = {1.0f * n, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f};
  f.residuals = {0.1f, 0.2f};
  return f;
}

TakeInfo Info(const std::string& id) {
  TakeInfo info;
  info.take_id = id;
  info.sentence_id = "s001";
  info.emotion = "happy";
  info.take_number = 1;
  return info;
}

TEST(RecorderAudio, JournalRoundTripsAudioBlocksBitForBit) {
  test::TempDir dir;
  const fs::path path = dir / kJournalFileName;
  auto rng = test::Rng(1);
  std::vector<AudioBlock> sent;
  {
    JournalWriter writer(path, Description(), {}, {}, Audio());
    for (std::uint32_t k = 0; k < 20; ++k) {
      sent.push_back(Block(rng, k * kBlock));
      sent.back().samples[3] = std::numeric_limits<float>::quiet_NaN();  // bit patterns survive
      writer.AppendAudio(sent.back());
      if (k % 4 == 0) writer.Append(FrameAt(k, kT0));
    }
    writer.Close();
    EXPECT_EQ(writer.audio_samples_appended(), 20u * kBlock);
    EXPECT_EQ(writer.durable_audio_samples(), 20u * kBlock);
  }
  const JournalContents contents = ReadJournal(path);
  ASSERT_TRUE(contents.audio);
  EXPECT_EQ(contents.audio->format.rate_hz, kRate);
  EXPECT_EQ(contents.audio->format.channels, 2);
  EXPECT_EQ(contents.audio->source, "pulse://test.monitor");
  EXPECT_TRUE(contents.closed);
  EXPECT_EQ(contents.frames.size(), 5u);
  ASSERT_EQ(contents.audio_blocks.size(), sent.size());
  for (std::size_t k = 0; k < sent.size(); ++k) {
    EXPECT_EQ(contents.audio_blocks[k].first_sample, sent[k].first_sample);
    EXPECT_EQ(contents.audio_blocks[k].host_ns, sent[k].host_ns);
    ASSERT_EQ(contents.audio_blocks[k].samples.size(), sent[k].samples.size());
    EXPECT_EQ(std::memcmp(contents.audio_blocks[k].samples.data(), sent[k].samples.data(), sent[k].samples.size() * 4), 0);
  }
}

TEST(RecorderAudio, ADamagedAudioRecordCostsOnlyThatBlock) {
  test::TempDir dir;
  const fs::path path = dir / kJournalFileName;
  auto rng = test::Rng(2);
  {
    JournalWriter writer(path, Description(), {}, {}, Audio());
    for (std::uint32_t k = 0; k < 6; ++k) writer.AppendAudio(Block(rng, k * kBlock));
    writer.Close();
  }
  std::string bytes = io::ReadFileBytes(path);
  const JournalContents whole = ParseJournal(bytes, "j");
  ASSERT_EQ(whole.audio_blocks.size(), 6u);
  // Flip one sample byte of the fourth block: its checksum fails; the blocks around it stay.
  const std::size_t record = bytes.size() - 28 - 3 * (12 + 24 + kBlock * 2 * 4);
  bytes[record + 40] = static_cast<char>(bytes[record + 40] ^ 0x40);
  const JournalContents damaged = ParseJournal(bytes, "j");
  EXPECT_EQ(damaged.audio_blocks.size(), 5u);
  EXPECT_EQ(damaged.audio_blocks[3].first_sample, static_cast<std::uint64_t>(4 * kBlock));  // the fifth: the fourth is lost
  EXPECT_NE(damaged.stop_reason.find("checksum mismatch"), std::string::npos) << damaged.stop_reason;
  EXPECT_TRUE(damaged.closed);
}

TEST(RecorderAudio, TakeGetsItsRecordingWithLostSamplesAsSilence) {
  test::TempDir session;
  auto rng = test::Rng(3);
  TakeRecorder recorder;
  recorder.Begin(session.path(), Info("s001-happy-1"), Description(), Audio());
  std::vector<AudioBlock> sent;
  for (std::uint64_t k = 0; k < 30; ++k) {
    if (k == 12 || k == 13) continue;  // two blocks lost by the source: its counter jumps
    sent.push_back(Block(rng, k * kBlock));
  }
  // Frame 1 arrives 123.4 ms after audio sample 0 was captured; frames every 10 ms.
  const std::int64_t frame0_ns = kT0 + 123'400'000;
  std::size_t next_block = 0;
  for (std::uint32_t n = 1; n <= 20; ++n) {
    recorder.Add(FrameAt(n, frame0_ns + (n - 1) * 10'000'000));
    if (next_block < sent.size()) recorder.AddAudio(sent[next_block++]);
  }
  while (next_block < sent.size()) recorder.AddAudio(sent[next_block++]);
  EXPECT_EQ(recorder.audio_samples(), 28u * kBlock);
  const TakeSummary summary = recorder.Finish();
  EXPECT_EQ(summary.audio_samples, 30 * kBlock);
  ASSERT_TRUE(summary.audio_offset_estimate_s);
  EXPECT_NEAR(*summary.audio_offset_estimate_s, 0.1234, 1e-6);
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_NE(summary.warnings[0].find("960 audio samples"), std::string::npos) << summary.warnings[0];

  const core::TakeInfo info = core::TakeInfo::Load(session / "takes/s001-happy-1/take.json");
  EXPECT_EQ(info.audio_file, "takes/s001-happy-1/recording.wav");
  ASSERT_TRUE(info.recording);
  EXPECT_EQ(info.recording->audio_samples, 30 * kBlock);
  EXPECT_EQ(info.recording->audio_rate_hz, kRate);
  EXPECT_NEAR(info.recording->audio_offset_estimate_s.value_or(0), 0.1234, 1e-6);

  const core::AudioTrack audio = io::ReadAudio(session / "takes/s001-happy-1/recording.wav");
  ASSERT_EQ(audio.frame_count(), 30 * kBlock);
  ASSERT_EQ(audio.channel_count(), 2);
  EXPECT_EQ(audio.rate_hz, kRate);
  for (const AudioBlock& block : sent)
    for (std::int64_t s = 0; s < kBlock; ++s)
      for (int c = 0; c < 2; ++c)
        ASSERT_EQ(audio.samples(static_cast<std::int64_t>(block.first_sample) + s, c),
                  block.samples[static_cast<std::size_t>(s * 2 + c)]);
  for (std::int64_t s = 12 * kBlock; s < 14 * kBlock; ++s) ASSERT_EQ(audio.samples(s, 0), 0.0f);
}

TEST(RecorderAudio, AWildCounterJumpEndsTheAudioInsteadOfAllocatingIt) {
  test::TempDir session;
  auto rng = test::Rng(4);
  RecorderOptions options;
  options.audio.max_silence_s = 1.0;
  TakeRecorder recorder(options);
  recorder.Begin(session.path(), Info("s001-happy-1"), Description(), Audio());
  recorder.Add(FrameAt(1, kT0));
  for (std::uint64_t k = 0; k < 5; ++k) recorder.AddAudio(Block(rng, k * kBlock));
  recorder.AddAudio(Block(rng, std::uint64_t{1} << 40));  // 2^40 samples later: 260 days of audio
  recorder.AddAudio(Block(rng, (std::uint64_t{1} << 40) + kBlock));
  const TakeSummary summary = recorder.Finish();
  EXPECT_EQ(summary.audio_samples, 5 * kBlock);
  ASSERT_FALSE(summary.warnings.empty());
  EXPECT_NE(summary.warnings[0].find("jumped"), std::string::npos) << summary.warnings[0];
}

TEST(RecorderAudio, AnAudioInputThatSentNothingLeavesAMarkersOnlyTake) {
  test::TempDir session;
  TakeRecorder recorder;
  recorder.Begin(session.path(), Info("s001-happy-1"), Description(), Audio());
  recorder.Add(FrameAt(1, kT0));
  const TakeSummary summary = recorder.Finish();
  EXPECT_EQ(summary.audio_samples, 0);
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_NE(summary.warnings[0].find("delivered no audio"), std::string::npos);
  EXPECT_FALSE(core::TakeInfo::Load(session / "takes/s001-happy-1/take.json").audio_file);
  EXPECT_FALSE(fs::exists(session / "takes/s001-happy-1/recording.wav"));
}

TEST(RecorderAudio, AudioWithoutAnAudioHeaderIsCorruption) {
  // A writer made without audio cannot append it (programming error); a file claiming audio
  // records without the header is read up to that record.
  test::TempDir dir;
  const fs::path path = dir / kJournalFileName;
  auto rng = test::Rng(5);
  {
    JournalWriter writer(path, Description(), {}, {}, Audio());
    writer.AppendAudio(Block(rng, 0));
    writer.Close();
  }
  std::string bytes = io::ReadFileBytes(path);
  JournalAudio mono = Audio(1);
  test::TempDir other;
  {
    JournalWriter writer(other / kJournalFileName, Description(), {}, {}, mono);
    writer.Close();
  }
  // The stereo block under a mono header does not parse as that header says.
  const std::string mono_bytes = io::ReadFileBytes(other / kJournalFileName);
  const std::size_t mono_header = mono_bytes.size() - 28;
  const std::size_t stereo_header = bytes.size() - 28 - (12 + 24 + kBlock * 2 * 4);
  const std::string spliced = mono_bytes.substr(0, mono_header) + bytes.substr(stereo_header);
  const JournalContents contents = ParseJournal(spliced, "j");
  EXPECT_TRUE(contents.audio_blocks.empty());
  EXPECT_NE(contents.stop_reason.find("does not parse"), std::string::npos) << contents.stop_reason;
}

}  // namespace
}  // namespace facecap::acq

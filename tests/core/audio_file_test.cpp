// WAV and FLAC through libsndfile: multichannel, any rate, every encoding, and clear errors.
#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

core::AudioTrack RandomAudio(int channels, std::int64_t frames, double rate, std::uint64_t salt) {
  auto rng = test::Rng(salt);
  std::uniform_real_distribution<float> sample(-0.9f, 0.9f);
  core::AudioTrack audio(channels, frames, rate);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int c = 0; c < channels; ++c) audio.samples(f, c) = sample(rng);
  return audio;
}

struct Case {
  const char* extension;
  AudioEncoding encoding;
  float tolerance;  // half a quantisation step
};

class AudioRoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(AudioRoundTrip, KeepsChannelsRateAndSamples) {
  const Case c = GetParam();
  const core::AudioTrack audio = RandomAudio(3, 4410, 44100, 7);
  test::TempDir dir;
  const auto path = dir / (std::string("a") + c.extension);
  WriteAudio(audio, path, c.encoding);
  const core::AudioTrack back = ReadAudio(path);
  EXPECT_EQ(back.channel_count(), 3);
  EXPECT_EQ(back.frame_count(), 4410);
  EXPECT_EQ(back.rate_hz, 44100);
  EXPECT_LE((back.samples - audio.samples).cwiseAbs().maxCoeff(), c.tolerance);
  const std::string head = ReadFileHead(path, 64);
  EXPECT_TRUE(SniffAudio(std::span(reinterpret_cast<const std::uint8_t*>(head.data()), head.size())));
}

INSTANTIATE_TEST_SUITE_P(Encodings, AudioRoundTrip,
                         ::testing::Values(Case{".wav", AudioEncoding::kPcm16, 1.0f / 32768},
                                           Case{".wav", AudioEncoding::kPcm24, 1.0f / 8388608},
                                           Case{".wav", AudioEncoding::kFloat32, 0.0f},
                                           Case{".flac", AudioEncoding::kPcm16, 1.0f / 32768},
                                           Case{".FLAC", AudioEncoding::kPcm24, 1.0f / 8388608}));

TEST(AudioFile, OddRatesAndChannelNamesOfChannels) {
  const core::AudioTrack audio = RandomAudio(2, 1000, 7350, 8);
  test::TempDir dir;
  WriteAudio(audio, dir / "odd.wav", AudioEncoding::kFloat32);
  const core::AudioTrack back = ReadAudio(dir / "odd.wav");
  EXPECT_EQ(back.rate_hz, 7350);
  EXPECT_EQ(back.Channel(1), audio.Channel(1));
}

TEST(AudioFile, ClipsInsteadOfWrapping) {
  core::AudioTrack audio(1, 2, 8000);
  audio.samples(0, 0) = 1.7f;
  audio.samples(1, 0) = -3.0f;
  test::TempDir dir;
  WriteAudio(audio, dir / "clip.wav");
  const core::AudioTrack back = ReadAudio(dir / "clip.wav");
  EXPECT_GT(back.samples(0, 0), 0.99f);
  EXPECT_LE(back.samples(1, 0), -0.99f);
}

TEST(AudioFile, ErrorsNameTheFile) {
  test::TempDir dir;
  test::WriteText(dir / "not_audio.wav", "RIFF....WAVEjunk that is not a wave file");
  try {
    ReadAudio(dir / "not_audio.wav");
    FAIL();
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("not_audio.wav"), std::string::npos);
  }
  test::WriteText(dir / "empty.wav", "");
  EXPECT_THROW(ReadAudio(dir / "empty.wav"), FormatError);
  EXPECT_THROW(ReadAudio(dir / "absent.wav"), IoError);
  const core::AudioTrack audio = RandomAudio(1, 10, 8000, 9);
  EXPECT_THROW(WriteAudio(audio, dir / "a.mp3"), Error);
  EXPECT_THROW(WriteAudio(audio, dir / "a.flac", AudioEncoding::kFloat32), Error);
  EXPECT_THROW(WriteAudio(core::AudioTrack(), dir / "none.wav"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "none.wav"));
}

// A WAV whose header claims far more data than the file holds reads the samples that exist.
TEST(AudioFile, LyingDataSizeReadsWhatExists) {
  const core::AudioTrack audio = RandomAudio(1, 1000, 16000, 10);
  test::TempDir dir;
  WriteAudio(audio, dir / "lie.wav");
  std::string bytes = ReadFileBytes(dir / "lie.wav");
  const auto data = bytes.find("data");
  ASSERT_NE(data, std::string::npos);
  const std::uint32_t huge = 0x7ffffff0;
  std::memcpy(bytes.data() + data + 4, &huge, 4);
  bytes.resize(bytes.size() - 500);  // and cut the file
  test::WriteText(dir / "lie.wav", bytes);
  const core::AudioTrack back = ReadAudio(dir / "lie.wav");
  EXPECT_EQ(back.frame_count(), 750);
  EXPECT_LE((back.samples.topRows(750) - audio.samples.topRows(750)).cwiseAbs().maxCoeff(), 1.0f / 32768);
}

}  // namespace
}  // namespace facecap::io

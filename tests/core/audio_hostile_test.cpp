// WAV and FLAC headers that lie, and FLAC's silence that really decodes to billions of samples:
// a header is checked against the limits before a sample is decoded, decoding stops at the
// budget (AudioSampleBudget), and what is refused names the file and the rule.
#include <cstring>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

namespace fs = std::filesystem;

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string Encoded(const core::AudioTrack& audio, const std::string& extension) {
  test::TempDir dir;
  const fs::path path = dir / ("a" + extension);
  WriteAudio(audio, path);
  return ReadFileBytes(path);
}

// FLAC's STREAMINFO (the first metadata block, at byte 8) keeps the total sample count in its
// last 36 bits before the MD5: the low nibble of byte 21 and bytes 22..25.
std::string WithFlacTotal(std::string flac, std::uint64_t total) {
  EXPECT_EQ(flac.substr(0, 4), "fLaC");
  flac[21] = static_cast<char>((static_cast<std::uint8_t>(flac[21]) & 0xf0) | ((total >> 32) & 0x0f));
  for (int i = 0; i < 4; ++i) flac[22 + i] = static_cast<char>((total >> (24 - 8 * i)) & 0xff);
  return flac;
}

// A refusal naming `source` and each of `words`.
template <typename Read>
void ExpectRefused(Read&& read, const std::string& source, const std::vector<std::string>& words) {
  try {
    const core::AudioTrack audio = read();
    ADD_FAILURE() << "accepted: " << audio.frame_count() << " frames × " << audio.channel_count();
  } catch (const FormatError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(source), std::string::npos) << message;
    for (const auto& word : words) EXPECT_NE(message.find(word), std::string::npos) << word << " in: " << message;
  }
}

TEST(AudioHostile, BudgetFollowsTheFileSize) {
  EXPECT_EQ(AudioSampleBudget(0), kAudioSampleAllowance);
  EXPECT_EQ(AudioSampleBudget(1000), kAudioSampleAllowance);
  EXPECT_EQ(AudioSampleBudget(std::uint64_t{1} << 30), (std::int64_t{1} << 30) * kMaxAudioSamplesPerByte);
  EXPECT_GT(AudioSampleBudget(~std::uint64_t{0}), 0);  // saturates, never overflows
}

// The file: a small FLAC whose header declares 1.3e9 samples. Refused from the header.
TEST(AudioHostile, FlacDeclaringBillionsOfSamplesIsRefusedBeforeDecoding) {
  const std::string flac = WithFlacTotal(Encoded(core::AudioTrack(1, 4800, 48000), ".flac"), 1300000000);
  ExpectRefused([&] { return ParseAudio(Bytes(flac), "lying.flac"); }, "lying.flac",
                {"1300000000 frames", "at most 16777216 samples"});
  test::TempDir dir;
  test::WriteText(dir / "lying.flac", flac);
  ExpectRefused([&] { return ReadAudio(dir / "lying.flac"); }, "lying.flac", {"1300000000 frames"});
}

// Real silence: 2^24 + 1 s of it compresses to a few dozen KB and decodes past the allowance.
TEST(AudioHostile, FlacOfSilenceBeyondTheBudgetIsRefused) {
  const std::string flac = Encoded(core::AudioTrack(1, kAudioSampleAllowance + 48000, 48000), ".flac");
  ASSERT_LT(flac.size(), 200000u);  // the point: far more samples than bytes
  ExpectRefused([&] { return ParseAudio(Bytes(flac), "silence.flac"); }, "silence.flac",
                {"16825216 frames", "cut it into takes"});
  // With the length unknown (0 in STREAMINFO, as a streaming encoder leaves it), decoding itself
  // stops at the budget.
  ExpectRefused([&] { return ParseAudio(Bytes(WithFlacTotal(flac, 0)), "streamed.flac"); }, "streamed.flac",
                {"decodes to more than 16777216 frames", "cut it into takes"});
  // Silence within the allowance is audio like any other.
  const std::string minute = Encoded(core::AudioTrack(2, 60 * 48000, 48000), ".flac");
  const core::AudioTrack back = ParseAudio(Bytes(minute), "minute.flac");
  EXPECT_EQ(back.frame_count(), 60 * 48000);
  EXPECT_EQ(back.channel_count(), 2);
  EXPECT_EQ(back.samples.cwiseAbs().maxCoeff(), 0.0f);
}

// WAV's "fmt " chunk: channels (bytes 22–23) and rate (24–27) of a canonical 44-byte header.
std::string WithWavFormat(std::string wav, std::uint16_t channels, std::uint32_t rate) {
  EXPECT_EQ(wav.substr(12, 4), "fmt ");
  std::memcpy(&wav[22], &channels, 2);
  std::memcpy(&wav[24], &rate, 4);
  return wav;
}

TEST(AudioHostile, WavHeadersOutsideTheLimitsAreRefused) {
  const std::string wav = Encoded(core::AudioTrack(1, 100, 8000), ".wav");
  ExpectRefused([&] { return ParseAudio(Bytes(WithWavFormat(wav, 1, 2000000000)), "fast.wav"); }, "fast.wav",
                {"1..1000000 Hz", "2000000000 Hz"});
  // A data chunk that claims 2 GB in a file of 244 bytes: libsndfile reads what is there.
  std::string long_data = wav;
  const std::size_t data = long_data.find("data");
  ASSERT_NE(data, std::string::npos);
  const std::uint32_t claimed = 0x7ffffff0u;
  std::memcpy(&long_data[data + 4], &claimed, 4);
  const core::AudioTrack back = ParseAudio(Bytes(long_data), "long.wav");
  EXPECT_EQ(back.frame_count(), 100);
}

TEST(AudioHostile, MemoryAndFileReadersAgree) {
  core::AudioTrack audio(3, 1000, 16000);
  for (std::int64_t f = 0; f < 1000; ++f)
    for (int c = 0; c < 3; ++c) audio.samples(f, c) = static_cast<float>((f * 7 + c * 13) % 200 - 100) / 128.0f;
  for (const char* extension : {".wav", ".flac"}) {
    test::TempDir dir;
    WriteAudio(audio, dir / (std::string("a") + extension));
    const core::AudioTrack from_file = ReadAudio(dir / (std::string("a") + extension));
    const core::AudioTrack from_memory = ParseAudio(Bytes(ReadFileBytes(dir / (std::string("a") + extension))), "a");
    EXPECT_EQ(from_file.samples, from_memory.samples) << extension;
    EXPECT_EQ(from_file.rate_hz, 16000.0);
    EXPECT_EQ((from_file.samples - audio.samples).cwiseAbs().maxCoeff(), 0.0f) << extension;
  }
  ExpectRefused([&] { return ParseAudio(Bytes(std::string("RIFF....WAVEjunk")), "junk.wav"); }, "junk.wav",
                {"libsndfile"});
}

}  // namespace
}  // namespace facecap::io

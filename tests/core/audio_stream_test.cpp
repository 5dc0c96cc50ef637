// Audio read and written in pieces (core/io/audio_stream.h): stored samples read and converted
// exactly as libsndfile decodes them, WAV layouts that are not the canonical 44-byte header,
// files libsndfile must decode (FLAC, 8-bit), and atomic writes of stored and float frames.
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/audio_stream.h"
#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

namespace fs = std::filesystem;

core::AudioTrack RandomAudio(int channels, std::int64_t frames, double rate, std::uint64_t salt) {
  auto rng = test::Rng(salt);
  std::uniform_real_distribution<float> sample(-0.99f, 0.99f);
  core::AudioTrack audio(channels, frames, rate);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int c = 0; c < channels; ++c) audio.samples(f, c) = sample(rng);
  audio.samples(0, 0) = -1.0f;  // full scale both ways
  audio.samples(1, 0) = 1.0f;
  return audio;
}

// Frames [first, first + count) read through the reader, as floats.
std::vector<float> FloatRange(const AudioReader& reader, std::int64_t first, std::int64_t count, std::int64_t* got) {
  std::vector<float> out(static_cast<std::size_t>(count * reader.channel_count()), -7.0f);
  *got = reader.ReadFloat(first, count, out.data());
  return out;
}

void ExpectSameAsReadAudio(const fs::path& path, std::int64_t first, std::int64_t count) {
  const core::AudioTrack whole = ReadAudio(path);
  const AudioReader reader(path);
  ASSERT_EQ(reader.channel_count(), whole.channel_count());
  ASSERT_EQ(reader.frame_count(), whole.frame_count());
  EXPECT_EQ(reader.rate_hz(), whole.rate_hz);
  std::int64_t got = 0;
  const std::vector<float> part = FloatRange(reader, first, count, &got);
  ASSERT_EQ(got, std::min(count, whole.frame_count() - first));
  for (std::int64_t f = 0; f < got; ++f)
    for (int c = 0; c < whole.channel_count(); ++c)
      ASSERT_EQ(part[static_cast<std::size_t>(f * whole.channel_count() + c)], whole.samples(first + f, c))
          << path << " frame " << first + f << " channel " << c;
}

struct Case {
  const char* name;
  AudioEncoding encoding;
};

class StoredWav : public ::testing::TestWithParam<Case> {};

// What the reader converts from stored bytes is bit for bit what libsndfile decodes, and the
// stored bytes it reads are the file's own.
TEST_P(StoredWav, ReadsConvertsAndMapsAsLibsndfileDecodes) {
  const Case c = GetParam();
  const core::AudioTrack audio = RandomAudio(3, 100000, 48000, 11);
  test::TempDir dir;
  const fs::path path = dir / "a.wav";
  WriteAudio(audio, path, c.encoding);
  const AudioReader reader(path);
  ASSERT_EQ(reader.stored_encoding(), c.encoding);
  ExpectSameAsReadAudio(path, 0, 100000);
  ExpectSameAsReadAudio(path, 12345, 54321);
  ExpectSameAsReadAudio(path, 99990, 50);  // runs past the end: 10 frames

  const int frame_bytes = 3 * StoredSampleBytes(c.encoding);
  const std::string file = ReadFileBytes(path);
  const std::size_t data = file.find("data") + 8;
  std::vector<std::uint8_t> all(static_cast<std::size_t>(100000 * frame_bytes));
  EXPECT_EQ(reader.ReadStored(0, 100000, all.data()), 100000);
  EXPECT_EQ(std::memcmp(all.data(), file.data() + data, all.size()), 0);
  EXPECT_EQ(file.size(), data + all.size());  // no chunk after the samples: they are all of it
  std::vector<std::uint8_t> stored(static_cast<std::size_t>(1000 * frame_bytes));
  EXPECT_EQ(reader.ReadStored(777, 1000, stored.data()), 1000);
  EXPECT_EQ(std::memcmp(stored.data(), file.data() + data + 777 * frame_bytes, stored.size()), 0);
  EXPECT_EQ(reader.ReadStored(99999, 1000, stored.data()), 1);
  EXPECT_EQ(reader.ReadStored(200000, 10, stored.data()), 0);
}

INSTANTIATE_TEST_SUITE_P(Encodings, StoredWav,
                         ::testing::Values(Case{"pcm16", AudioEncoding::kPcm16}, Case{"pcm24", AudioEncoding::kPcm24},
                                           Case{"float32", AudioEncoding::kFloat32}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

void Put16(std::string& s, int v) { s += static_cast<char>(v & 0xff), s += static_cast<char>((v >> 8) & 0xff); }
void Put32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s += static_cast<char>((v >> (8 * i)) & 0xff);
}

// A hand-made WAV: WAVE_FORMAT_EXTENSIBLE (or plain PCM), a LIST chunk of odd size (padded)
// before the samples and another chunk after them.
std::string HandMadeWav(bool extensible, int bits, const std::vector<std::int32_t>& samples, int channels) {
  const int bytes = bits / 8;
  std::string fmt;
  Put16(fmt, extensible ? 0xFFFE : 1);
  Put16(fmt, channels);
  Put32(fmt, 8000);
  Put32(fmt, static_cast<std::uint32_t>(8000 * channels * bytes));
  Put16(fmt, channels * bytes);
  Put16(fmt, bits);
  if (extensible) {
    Put16(fmt, 22);
    Put16(fmt, bits);
    Put32(fmt, 0);  // channel mask
    const unsigned char pcm_guid[16] = {1, 0, 0, 0, 0, 0, 0x10, 0, 0x80, 0, 0, 0xaa, 0, 0x38, 0x9b, 0x71};
    fmt.append(reinterpret_cast<const char*>(pcm_guid), 16);
  }
  std::string data;
  for (std::int32_t v : samples)
    for (int b = 0; b < bytes; ++b) data += static_cast<char>((static_cast<std::uint32_t>(v) >> (8 * b)) & 0xff);
  std::string body = "WAVE";
  body += "fmt ";
  Put32(body, static_cast<std::uint32_t>(fmt.size()));
  body += fmt;
  body += "LIST";
  Put32(body, 5);
  body += std::string("INFOx") + '\0';  // 5 bytes and the pad byte
  body += "data";
  Put32(body, static_cast<std::uint32_t>(data.size()));
  body += data;
  if (data.size() % 2) body += '\0';
  body += "junk";
  Put32(body, 4);
  body += "abcd";
  std::string file = "RIFF";
  Put32(file, static_cast<std::uint32_t>(body.size()));
  return file + body;
}

TEST(AudioReader, ExtensibleHeaderAndChunksAroundTheSamples) {
  test::TempDir dir;
  std::vector<std::int32_t> samples;
  for (int i = 0; i < 3001 * 2; ++i) samples.push_back(((i * 7919) % 65536) - 32768);
  test::WriteText(dir / "ext.wav", HandMadeWav(true, 16, samples, 2));
  EXPECT_EQ(AudioReader(dir / "ext.wav").stored_encoding(), AudioEncoding::kPcm16);
  ExpectSameAsReadAudio(dir / "ext.wav", 0, 3001);
  std::vector<std::int32_t> wide;
  for (int i = 0; i < 999; ++i) wide.push_back(((i * 104729) % 16777216) - 8388608);
  test::WriteText(dir / "pcm24.wav", HandMadeWav(false, 24, wide, 1));  // odd data size: padded
  EXPECT_EQ(AudioReader(dir / "pcm24.wav").stored_encoding(), AudioEncoding::kPcm24);
  ExpectSameAsReadAudio(dir / "pcm24.wav", 0, 999);
}

// Encodings that are not read as stored are decoded by libsndfile, the same values as ReadAudio.
TEST(AudioReader, FlacAndEightBitAreDecoded) {
  test::TempDir dir;
  WriteAudio(RandomAudio(2, 20000, 16000, 12), dir / "a.flac", AudioEncoding::kPcm24);
  EXPECT_FALSE(AudioReader(dir / "a.flac").stored_encoding());
  ExpectSameAsReadAudio(dir / "a.flac", 0, 20000);
  ExpectSameAsReadAudio(dir / "a.flac", 15000, 9000);
  std::vector<std::int32_t> bytes;
  for (int i = 0; i < 500; ++i) bytes.push_back((i * 37) % 256);
  test::WriteText(dir / "u8.wav", HandMadeWav(false, 8, bytes, 1));
  const AudioReader eight(dir / "u8.wav");
  EXPECT_FALSE(eight.stored_encoding());
  std::uint8_t byte = 0;
  EXPECT_THROW(eight.ReadStored(0, 1, &byte), Error);
  ExpectSameAsReadAudio(dir / "u8.wav", 100, 300);
}

// A data size beyond the file (as a recorder killed mid-write leaves it) is decoded by libsndfile,
// which reads what exists; the reader gives the same.
TEST(AudioReader, LyingDataSizeReadsWhatExists) {
  test::TempDir dir;
  WriteAudio(RandomAudio(1, 1000, 16000, 13), dir / "lie.wav");
  std::string bytes = ReadFileBytes(dir / "lie.wav");
  const std::uint32_t huge = 0x7ffffff0;
  std::memcpy(bytes.data() + bytes.find("data") + 4, &huge, 4);
  bytes.resize(bytes.size() - 500);
  test::WriteText(dir / "lie.wav", bytes);
  EXPECT_EQ(AudioReader(dir / "lie.wav").frame_count(), 750);
  ExpectSameAsReadAudio(dir / "lie.wav", 0, 750);
}

// FLAC's STREAMINFO total (36 bits ending at byte 25) set to 0: "unknown", as a streaming encoder
// leaves it, so only decoding can tell how long the file is.
std::string WithUnknownFlacLength(std::string flac) {
  flac[21] = static_cast<char>(static_cast<std::uint8_t>(flac[21]) & 0xf0);
  for (int i = 22; i < 26; ++i) flac[i] = 0;
  return flac;
}

// Real silence compresses to almost nothing: decoding in parts stops at the budget as ReadAudio's.
TEST(AudioReader, DecodingStopsAtTheBudget) {
  test::TempDir dir;
  WriteAudio(core::AudioTrack(1, kAudioSampleAllowance + 48000, 48000), dir / "silence.flac");
  test::WriteText(dir / "streamed.flac", WithUnknownFlacLength(ReadFileBytes(dir / "silence.flac")));
  const AudioReader reader(dir / "streamed.flac");
  std::vector<float> block(1 << 20);
  std::int64_t first = 0;
  try {
    while (const std::int64_t got = reader.ReadFloat(first, 1 << 20, block.data())) first += got;
    ADD_FAILURE() << "decoded " << first << " frames";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("decodes to more than 16777216 frames"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("streamed.flac"), std::string::npos) << error.what();
  }
  EXPECT_LE(first, kAudioSampleAllowance);
}

TEST(AudioReader, RefusesWhatReadAudioRefuses) {
  test::TempDir dir;
  test::WriteText(dir / "junk.wav", "RIFF....WAVEjunk that is not a wave file");
  try {
    AudioReader reader(dir / "junk.wav");
    FAIL();
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("junk.wav"), std::string::npos) << error.what();
  }
  EXPECT_THROW(AudioReader(dir / "absent.wav"), IoError);
  fs::create_directories(dir / "folder.wav");
  EXPECT_THROW(AudioReader(dir / "folder.wav"), IoError);
}

// Stored frames copied from one file to another keep their bytes; silence is zeros; the file is
// there only after Commit, and an abandoned writer leaves nothing.
TEST(AudioWriter, StoredFramesSilenceAndAtomicity) {
  const core::AudioTrack audio = RandomAudio(2, 5000, 48000, 14);
  test::TempDir dir;
  WriteAudio(audio, dir / "source.wav", AudioEncoding::kPcm24);
  const AudioReader source(dir / "source.wav");
  std::vector<std::uint8_t> stored(static_cast<std::size_t>(3000 * 2 * 3));
  ASSERT_EQ(source.ReadStored(1000, 3000, stored.data()), 3000);
  {
    AudioWriter writer(dir / "cut.wav", 2, 48000, AudioEncoding::kPcm24);
    writer.WriteSilence(10);
    writer.WriteStored(stored.data(), 3000);
    writer.WriteSilence(5000);
    EXPECT_FALSE(fs::exists(dir / "cut.wav"));
    writer.Commit(false);
  }
  const core::AudioTrack whole = ReadAudio(dir / "source.wav");
  const core::AudioTrack cut = ReadAudio(dir / "cut.wav");
  ASSERT_EQ(cut.frame_count(), 8010);
  EXPECT_EQ(cut.samples.topRows(10).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_TRUE(cut.samples.middleRows(10, 3000) == whole.samples.middleRows(1000, 3000));
  EXPECT_EQ(cut.samples.bottomRows(5000).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ(AudioReader(dir / "cut.wav").stored_encoding(), AudioEncoding::kPcm24);
  {
    AudioWriter abandoned(dir / "abandoned.wav", 1, 8000, AudioEncoding::kFloat32);
    const float one = 0.5f;
    abandoned.WriteFloat(&one, 1);
  }
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_TRUE(entry.path().filename() == "source.wav" || entry.path().filename() == "cut.wav") << entry.path();
  AudioWriter flac(dir / "a.flac", 1, 8000, AudioEncoding::kPcm16);
  EXPECT_THROW(flac.WriteStored(stored.data(), 1), Error);
  EXPECT_THROW(AudioWriter(dir / "a.mp3", 1, 8000, AudioEncoding::kPcm16), Error);
}

}  // namespace
}  // namespace facecap::io

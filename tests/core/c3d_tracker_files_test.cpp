// C3D as trackers really write it (issue 20): ANALOG:FORMAT UNSIGNED in float files, QTM's missing
// sample placeholder in float files, frame counts that disagree (a stale header, POINT:FRAMES stuck
// at 65535), files that end early, int16 → float keeping residuals, and reading through a memory
// map. Each file is built byte by byte from the standard's layout (c3d_builder.h), as the vendor
// writes it.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/io/mapped_file.h"
#include "tests/core/c3d_builder.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

using test::Bytes;
using test::C3dFile;
using test::C3dFloat;
using test::C3dInt16;
using test::C3dParameter;

C3dParameter C3dText(std::string group, std::string name, const std::string& text) {
  return {std::move(group), std::move(name), -1, {static_cast<std::uint8_t>(text.size())},
          std::vector<std::uint8_t>(text.begin(), text.end())};
}
C3dParameter C3dInt16s(std::string group, std::string name, const std::vector<std::int16_t>& values) {
  C3dParameter p{std::move(group), std::move(name), 2, {static_cast<std::uint8_t>(values.size())}, {}};
  for (std::int16_t v : values) {
    p.data.push_back(static_cast<std::uint8_t>(v & 0xff));
    p.data.push_back(static_cast<std::uint8_t>((v >> 8) & 0xff));
  }
  return p;
}
C3dParameter C3dFloats(std::string group, std::string name, const std::vector<float>& values) {
  C3dParameter p{std::move(group), std::move(name), 4, {static_cast<std::uint8_t>(values.size())},
                 std::vector<std::uint8_t>(4 * values.size())};
  std::memcpy(p.data.data(), values.data(), 4 * values.size());
  return p;
}
void PutFloat(std::string& out, float value) { out.append(reinterpret_cast<const char*>(&value), 4); }
void PutInt16(std::string& out, std::int16_t value) {
  out.push_back(static_cast<char>(value & 0xff));
  out.push_back(static_cast<char>((value >> 8) & 0xff));
}
// Data padded to whole 512-byte blocks, as writers do.
std::string Padded(std::string data) {
  data.resize((data.size() + 511) / 512 * 512, '\0');
  return data;
}

// A float file of `frames` frames of `points` markers (point p of frame f at (f, p, 1) + 100),
// POINT:FRAMES `point_frames`, header words 4/5 as given. No analog.
C3dFile FloatMarkers(std::uint64_t frames, std::uint16_t points, std::uint16_t last_frame, std::int16_t point_frames) {
  C3dFile file;
  file.points = points;
  file.first_frame = 1;
  file.last_frame = last_frame;
  file.scale = -0.1f;
  file.parameters = {C3dInt16("POINT", "USED", static_cast<std::int16_t>(points)), C3dFloat("POINT", "SCALE", -0.1f),
                     C3dFloat("POINT", "RATE", 100.0f), C3dInt16("POINT", "FRAMES", point_frames)};
  std::string data;
  for (std::uint64_t f = 0; f < frames; ++f)
    for (std::uint16_t p = 0; p < points; ++p) {
      PutFloat(data, 100.0f + static_cast<float>(f % 1000));
      PutFloat(data, 100.0f + p);
      PutFloat(data, 101.0f);
      PutFloat(data, 3.0f);  // residual byte 3, no cameras
    }
  file.data = Padded(std::move(data));
  return file;
}

bool Mentions(const std::vector<std::string>& warnings, const std::vector<std::string>& words) {
  for (const std::string& warning : warnings) {
    bool all = true;
    for (const std::string& word : words) all &= warning.find(word) != std::string::npos;
    if (all) return true;
  }
  return false;
}

// --- ANALOG:FORMAT UNSIGNED ----------------------------------------------------------------------
// BTK's parameterOverflow.c3d is a float file with FORMAT UNSIGNED and OFFSET −32768 (read: 32768):
// its raw values sit around 32768, and (raw − 32768) × scale is the force.
C3dFile UnsignedFloatAnalog() {
  C3dFile file;
  file.points = 1;
  file.analog_per_frame = 2;  // one channel, two samples per frame
  file.first_frame = 1;
  file.last_frame = 3;
  file.parameters = {C3dInt16("POINT", "USED", 1),         C3dFloat("POINT", "SCALE", -0.1f),
                     C3dFloat("POINT", "RATE", 100.0f),    C3dInt16("POINT", "FRAMES", 3),
                     C3dInt16("ANALOG", "USED", 1),        C3dFloat("ANALOG", "RATE", 200.0f),
                     C3dFloat("ANALOG", "GEN_SCALE", 1.0f), C3dFloats("ANALOG", "SCALE", {0.5f}),
                     C3dInt16s("ANALOG", "OFFSET", {-32768}), C3dText("ANALOG", "FORMAT", "UNSIGNED"),
                     C3dText("ANALOG", "LABELS", "PF1Fz")};
  std::string data;
  for (int f = 0; f < 3; ++f) {
    for (float v : {10.0f, 20.0f, 30.0f, 0.0f}) PutFloat(data, v);
    PutFloat(data, 32768.0f + 2.0f * f);       // (raw − 32768) × 0.5 = f
    PutFloat(data, 32768.0f - 4.0f * f - 1);   // −2f − 0.5
  }
  file.data = Padded(std::move(data));
  return file;
}

TEST(C3dTrackerFiles, UnsignedOffsetHoldsInFloatFiles) {
  const core::Take take = ParseC3d(Bytes(UnsignedFloatAnalog().Build()), "unsigned_float.c3d");
  ASSERT_EQ(take.analog.size(), 1u);
  EXPECT_EQ(take.analog[0].offset, 32768.0);
  EXPECT_EQ(take.metadata.at("c3d.analog_format"), "UNSIGNED");
  const std::vector<float> expected = {0.0f, -0.5f, 1.0f, -2.5f, 2.0f, -4.5f};
  EXPECT_EQ(take.analog[0].samples, expected);  // the old reader gave 32768.0, 32767.5, …

  // Written again, in float storage the file says UNSIGNED with the same OFFSET (no misread carried
  // forward); in int16 storage the counts are shifted into signed range. Values stay exact.
  const core::Take as_float = ParseC3d(Bytes(SerializeC3d(take)), "again.c3d");
  EXPECT_EQ(as_float.metadata.at("c3d.analog_format"), "UNSIGNED");
  EXPECT_EQ(as_float.analog[0].offset, 32768.0);
  EXPECT_EQ(as_float.analog[0].samples, expected);
  C3dWriteOptions int16;
  int16.storage = C3dWriteOptions::Storage::kInt16;
  const core::Take as_int16 = ParseC3d(Bytes(SerializeC3d(take, int16)), "again16.c3d");
  EXPECT_EQ(as_int16.analog[0].samples, expected);
}

TEST(C3dTrackerFiles, UnsignedAndNegativeOffsetsInOneFloatFile) {
  // One FORMAT covers every channel: a channel whose offset is negative stores physical values.
  core::Take take({"A"}, 2, 100.0);
  take.Position(0, 0) = take.Position(1, 0) = Eigen::Vector3f(1, 2, 3);
  take.flags.setConstant(core::kMeasured);
  take.residuals.setZero();
  for (double offset : {32768.0, -100.0}) {
    core::AnalogChannel channel;
    channel.name = "ch" + std::to_string(static_cast<int>(offset));
    channel.rate_hz = 100.0;
    channel.scale = 0.25;
    channel.offset = offset;
    channel.samples = {1.25f, -3.5f};
    take.analog.push_back(channel);
  }
  const core::Take back = ParseC3d(Bytes(SerializeC3d(take)), "mixed.c3d");
  EXPECT_EQ(back.metadata.at("c3d.analog_format"), "UNSIGNED");
  EXPECT_EQ(back.analog[0].offset, 32768.0);
  EXPECT_EQ(back.analog[1].offset, 0.0);
  EXPECT_EQ(back.analog[1].scale, 1.0);
  for (int c = 0; c < 2; ++c) EXPECT_EQ(back.analog[c].samples, take.analog[c].samples) << c;
}

TEST(C3dTrackerFiles, BtkParameterOverflowForcesInNewtons) {
  FACECAP_REAL_FILE(path, "c3d/broken/parameterOverflow.c3d");
  const core::Take take = ReadC3d(path);
  EXPECT_EQ(take.metadata.at("c3d.analog_format"), "UNSIGNED");
  const auto channel = std::find_if(take.analog.begin(), take.analog.end(), [](const auto& c) { return c.name == "PF1Fz"; });
  ASSERT_NE(channel, take.analog.end());
  EXPECT_NEAR(channel->samples[0], -2.99, 0.01);  // −2932.1 N with OFFSET read signed
}

// --- QTM's placeholder in float files --------------------------------------------------------------
// QTM marks a missing sample in a float file with x = y = z = 0 and a fourth word of 65535.0: the
// 16-bit word 0xFFFF, −1 as int16, which is "missing" in an int16 file as well.
TEST(C3dTrackerFiles, QtmPlaceholderIsMissingInBothStorages) {
  const std::uint16_t points = 4;
  C3dFile file;
  file.points = points;
  file.first_frame = 1;
  file.last_frame = 2;
  file.parameters = {C3dInt16("POINT", "USED", points), C3dFloat("POINT", "SCALE", -0.05f),
                     C3dFloat("POINT", "RATE", 200.0f), C3dInt16("POINT", "FRAMES", 2)};
  std::string data;
  for (int f = 0; f < 2; ++f) {
    for (float v : {10.0f, 20.0f, 30.0f, 5.0f * 256 + 12}) PutFloat(data, v);  // cameras 0,2; residual 12
    for (float v : {0.0f, 0.0f, 0.0f, 65535.0f}) PutFloat(data, v);            // QTM's placeholder
    for (float v : {0.0f, 0.0f, 0.0f, 0.0f}) PutFloat(data, v);                // a real point at the origin
    for (float v : {1.0f, 2.0f, 3.0f, -1.0f}) PutFloat(data, v);               // the standard's missing
  }
  file.data = Padded(data);
  const core::Take take = ParseC3d(Bytes(file.Build()), "qtm_float.c3d");
  ASSERT_EQ(take.frame_count(), 2);
  for (int f = 0; f < 2; ++f) {
    EXPECT_TRUE(take.IsPresent(f, 0));
    EXPECT_EQ(take.camera_masks(f, 0), 5);
    EXPECT_FLOAT_EQ(take.residuals(f, 0), 12 * 0.05f);
    EXPECT_FALSE(take.IsPresent(f, 1)) << "QTM's placeholder read as a marker at the origin";
    EXPECT_TRUE(std::isnan(take.Position(f, 1).x()));
    EXPECT_EQ(take.residuals(f, 1), -1.0f);
    EXPECT_TRUE(take.IsPresent(f, 2));
    EXPECT_EQ(take.Position(f, 2), Eigen::Vector3f::Zero());
    EXPECT_FALSE(take.IsPresent(f, 3));
  }
  // The same words in an int16 file read the same way.
  C3dFile int16 = file;
  int16.scale = 0.05f;
  int16.parameters[1] = C3dFloat("POINT", "SCALE", 0.05f);
  std::string words;
  for (int f = 0; f < 2; ++f)
    for (std::int16_t v : {200, 400, 600, 5 * 256 + 12, 0, 0, 0, -1, 0, 0, 0, 0, 20, 40, 60, -1}) PutInt16(words, v);
  int16.data = Padded(words);
  const core::Take same = ParseC3d(Bytes(int16.Build()), "qtm_int16.c3d");
  for (int f = 0; f < 2; ++f)
    for (int m = 0; m < points; ++m) {
      EXPECT_EQ(same.IsPresent(f, m), take.IsPresent(f, m)) << f << " " << m;
      if (take.IsPresent(f, m)) {
        EXPECT_EQ(same.residuals(f, m), take.residuals(f, m));
      }
    }
  // Written and read again, the placeholder stays missing.
  const core::Take back = ParseC3d(Bytes(SerializeC3d(take)), "again.c3d");
  EXPECT_FALSE(back.IsPresent(0, 1));
  EXPECT_TRUE(back.IsPresent(0, 2));
}

// In QTM's own files every sample whose word is negative as int16 is missing, and no other: counted
// from the bytes by this test, independently of the reader.
TEST(C3dTrackerFiles, RealQtmFilesMissingSamplesAreTheirNegativeWords) {
  for (const char* name : {"c3d/qtm/Qualisys.c3d", "c3d/qtm/FP_Type3.c3d"}) {
    FACECAP_REAL_FILE(path, name);
    const C3dReadResult read = ReadC3dWithRepairs(path);
    const core::Take& take = read.take;
    EXPECT_TRUE(read.warnings.empty()) << name << ": " << (read.warnings.empty() ? "" : read.warnings[0]);
    EXPECT_FALSE(read.truncated);
    const std::string bytes = ReadFileBytes(path);
    auto word = [&](std::size_t k) {
      return static_cast<std::uint16_t>(static_cast<std::uint8_t>(bytes[2 * (k - 1)]) |
                                        (static_cast<std::uint8_t>(bytes[2 * (k - 1) + 1]) << 8));
    };
    const std::size_t data_start = 512 * (word(9) - 1);
    const std::size_t frame_bytes = 4 * (4 * static_cast<std::size_t>(word(2)) + word(3));
    std::int64_t missing = 0, at_origin = 0;
    for (std::int64_t f = 0; f < take.frame_count(); ++f)
      for (int m = 0; m < take.marker_count(); ++m) {
        float v[4];
        std::memcpy(v, &bytes[data_start + f * frame_bytes + 16 * m], 16);
        const bool negative = !(v[3] >= 0) || ((static_cast<std::uint32_t>(v[3]) & 0x8000u) != 0);
        ASSERT_EQ(take.IsPresent(f, m), !negative) << name << " frame " << f << " marker " << m;
        missing += negative;
        at_origin += take.IsPresent(f, m) && take.Position(f, m).isZero();
      }
    EXPECT_EQ(at_origin, 0) << name;
    EXPECT_NEAR(take.PresentFraction(), 1.0 - static_cast<double>(missing) / (take.frame_count() * take.marker_count()), 1e-12);
  }
}

// --- Frame counts -------------------------------------------------------------------------------
TEST(C3dTrackerFiles, StaleHeaderLastFrameIsOutvotedByPointFramesAndData) {
  // 450 frames of data and POINT:FRAMES = 450; the header's last frame was left at 444.
  const C3dReadResult read = ParseC3dWithRepairs(Bytes(FloatMarkers(450, 3, 444, 450).Build()), "stale.c3d");
  EXPECT_EQ(read.take.frame_count(), 450);  // 444 before
  EXPECT_FALSE(read.truncated);
  EXPECT_TRUE(Mentions(read.warnings, {"header words 4 and 5 say 444", "POINT:FRAMES says 450", "450 frames were read"}))
      << (read.warnings.empty() ? "no warning" : read.warnings[0]);
  EXPECT_FLOAT_EQ(read.take.Position(449, 2).x(), 100.0f + 449);
  // POINT:FRAMES stale instead: the header and the data win.
  const C3dReadResult other = ParseC3dWithRepairs(Bytes(FloatMarkers(450, 3, 450, 444).Build()), "stale2.c3d");
  EXPECT_EQ(other.take.frame_count(), 450);
  EXPECT_EQ(other.warnings.size(), 1u);
}

TEST(C3dTrackerFiles, PointFrames65535WithoutTrialTakesTheDataLength) {
  // 70 000 frames, POINT:FRAMES = 65535 (the 16-bit limit), no TRIAL group, no LONG_FRAMES; the
  // header last frame saturated at 65535, or wrapped past it (70 000 − 65 536 = 4 464).
  for (std::uint16_t last : {std::uint16_t{65535}, std::uint16_t{4464}}) {
    const C3dReadResult read =
        ParseC3dWithRepairs(Bytes(FloatMarkers(70000, 1, last, static_cast<std::int16_t>(-1)).Build()), "long.c3d");
    EXPECT_EQ(read.take.frame_count(), 70000) << "header last frame " << last;  // 65535 before
    EXPECT_FALSE(read.truncated);
    EXPECT_TRUE(Mentions(read.warnings, {"at least 65535", "gives 70000 frames"})) << last;
    EXPECT_FLOAT_EQ(read.take.Position(69999, 0).x(), 100.0f + 69999 % 1000);
  }
  // A long file as the standard has it (saturated header words, TRIAL, LONG_FRAMES) reads without
  // a warning: "at least 65535" agrees with 70 000.
  core::Take take({"a"}, 70000, 100.0);
  take.positions.setConstant(1.0f);
  take.flags.setConstant(core::kMeasured);
  const C3dReadResult standard = ParseC3dWithRepairs(Bytes(SerializeC3d(take)), "standard_long.c3d");
  EXPECT_EQ(standard.take.frame_count(), 70000);
  EXPECT_TRUE(standard.warnings.empty()) << standard.warnings[0];
}

TEST(C3dTrackerFiles, ZeroPaddingOfTheLastBlockIsNotFrames) {
  // One marker = 16 bytes a frame: the last block's padding could hold 24 more "frames".
  C3dFile file = FloatMarkers(100, 1, 100, 110);  // POINT:FRAMES overstates; the data end at 100
  const C3dReadResult read = ParseC3dWithRepairs(Bytes(file.Build()), "padded.c3d");
  EXPECT_EQ(read.take.frame_count(), 100);
  EXPECT_FALSE(read.truncated);
  EXPECT_EQ(read.warnings.size(), 1u);
  // Only a lower bound (POINT:FRAMES = 65535 with more frames): the padding is not counted either.
  const C3dReadResult bound = ParseC3dWithRepairs(Bytes(FloatMarkers(65540, 1, 65535, -1).Build()), "bound.c3d");
  EXPECT_EQ(bound.take.frame_count(), 65540);
}

TEST(C3dTrackerFiles, BytesWithinTheLastBlockAreNotExtraFramesButBeyondItAre) {
  // Declared 97 (header and POINT:FRAMES agree), data for 100: the 3 more end inside the 512-byte
  // block of frame 97 (what c3d.org's Eb015pi.c3d does with its "451st frame"), so nothing is said.
  const C3dReadResult within = ParseC3dWithRepairs(Bytes(FloatMarkers(100, 1, 97, 97).Build()), "within.c3d");
  EXPECT_EQ(within.take.frame_count(), 97);
  EXPECT_TRUE(within.warnings.empty()) << within.warnings[0];
  // Declared 90, data for 100: 160 bytes past that block — the file holds more than it says.
  const C3dReadResult beyond = ParseC3dWithRepairs(Bytes(FloatMarkers(100, 1, 90, 90).Build()), "beyond.c3d");
  EXPECT_EQ(beyond.take.frame_count(), 90);
  EXPECT_TRUE(Mentions(beyond.warnings, {"100 complete frames", "10 more than the 90 declared"}))
      << (beyond.warnings.empty() ? "no warning" : beyond.warnings[0]);
}

// --- Truncated files ---------------------------------------------------------------------------
// Optotrak's sample: the header says 1149 frames and the file holds 29 complete ones (and part of
// the 30th). int16 storage, 6 markers, 2 analog channels at 2 samples a frame.
TEST(C3dTrackerFiles, TruncatedFileGivesItsCompleteFrames) {
  C3dFile file;
  file.points = 6;
  file.analog_per_frame = 4;
  file.first_frame = 1;
  file.last_frame = 1149;
  file.scale = 0.1f;
  file.parameters = {C3dInt16("POINT", "USED", 6),   C3dFloat("POINT", "SCALE", 0.1f), C3dFloat("POINT", "RATE", 50.0f),
                     C3dInt16("POINT", "FRAMES", static_cast<std::int16_t>(1149)), C3dInt16("ANALOG", "USED", 2),
                     C3dFloat("ANALOG", "RATE", 100.0f)};
  std::string data;
  for (int f = 0; f < 30; ++f) {
    for (int m = 0; m < 6; ++m)
      for (std::int16_t v : {static_cast<std::int16_t>(f), static_cast<std::int16_t>(m), std::int16_t{7}, std::int16_t{1}})
        PutInt16(data, v);
    for (int s = 0; s < 4; ++s) PutInt16(data, static_cast<std::int16_t>(100 * f + s));
  }
  const std::size_t frame_bytes = 2 * (4 * 6 + 4);
  file.data = data.substr(0, 29 * frame_bytes + frame_bytes / 2);  // cut inside frame 30
  const std::string bytes = file.Build();
  const C3dReadResult read = ParseC3dWithRepairs(Bytes(bytes), "optotrak.c3d");  // a FormatError before
  EXPECT_TRUE(read.truncated);
  ASSERT_EQ(read.take.frame_count(), 29);
  EXPECT_TRUE(Mentions(read.warnings, {"truncated", "1149", "holds 29 complete frames", "ends at byte " + std::to_string(bytes.size())}))
      << (read.warnings.empty() ? "no warning" : read.warnings[0]);
  EXPECT_FLOAT_EQ(read.take.Position(28, 5).x(), 2.8f);
  ASSERT_EQ(read.take.analog.size(), 2u);
  EXPECT_EQ(read.take.analog[0].samples.size(), 58u);
  EXPECT_EQ(read.take.analog[1].samples.back(), 100 * 28 + 3);
  // What is stored is bounded by the bytes: a header claiming 60 000 frames of a tiny file gives
  // only the frames the file holds.
  file.last_frame = 60000;
  file.parameters[3] = C3dInt16("POINT", "FRAMES", static_cast<std::int16_t>(60000));
  const C3dReadResult lying = ParseC3dWithRepairs(Bytes(file.Build()), "lying.c3d");
  EXPECT_EQ(lying.take.frame_count(), 29);
  EXPECT_TRUE(lying.truncated);
}

// --- int16 → float keeps residuals -------------------------------------------------------------
TEST(C3dTrackerFiles, Int16ToFloatKeepsResidualsExact) {
  auto rng = test::Rng(20);
  std::uniform_int_distribution<int> byte(0, 100), coordinate(-3000, 3000);
  core::Take take({"a", "b", "c"}, 50, 100.0);
  for (std::int64_t f = 0; f < 50; ++f)
    for (int m = 0; m < 3; ++m) {
      take.Position(f, m) = Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng)) * 0.1f;
      take.residuals(f, m) = static_cast<float>(byte(rng)) * 0.1f;
      take.flags(f, m) = core::kMeasured;
    }
  C3dWriteOptions int16;
  int16.storage = C3dWriteOptions::Storage::kInt16;
  int16.point_scale = 0.1;
  const core::Take source = ParseC3d(Bytes(SerializeC3d(take, int16)), "source16.c3d");
  const core::Take converted = ParseC3d(Bytes(SerializeC3d(source)), "converted.c3d");
  EXPECT_EQ(converted.metadata.at("c3d.storage"), "float");
  float worst = 0.0f;
  for (std::int64_t f = 0; f < 50; ++f)
    for (int m = 0; m < 3; ++m) worst = std::max(worst, std::abs(converted.residuals(f, m) - source.residuals(f, m)));
  EXPECT_EQ(worst, 0.0f);  // re-quantised to 1/255 of the largest residual before
  EXPECT_EQ(converted.positions, source.positions);
}

// --- Reading through a memory map ----------------------------------------------------------------
TEST(C3dTrackerFiles, ReadFromTheFileEqualsParsingItsBytes) {
  const test::TempDir dir;
  const std::string bytes = FloatMarkers(3000, 20, 3000, 3000).Build();
  test::WriteText(dir / "take.c3d", bytes);
  const MappedFile file(dir / "take.c3d");
  EXPECT_TRUE(file.mapped());
  ASSERT_EQ(file.bytes().size(), bytes.size());
  file.Release(0, bytes.size());  // given back pages read again from the file
  EXPECT_EQ(std::memcmp(file.bytes().data(), bytes.data(), bytes.size()), 0);
  const C3dReadResult from_file = ReadC3dWithRepairs(dir / "take.c3d");
  const C3dReadResult from_bytes = ParseC3dWithRepairs(Bytes(bytes), "take.c3d");
  EXPECT_EQ(from_file.take.positions, from_bytes.take.positions);
  EXPECT_EQ(from_file.take.residuals, from_bytes.take.residuals);
  // An empty file cannot be mapped; it is still a clear FormatError naming the file.
  test::WriteText(dir / "empty.c3d", "");
  try {
    ReadC3d(dir / "empty.c3d");
    ADD_FAILURE() << "accepted";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("empty.c3d"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace facecap::io

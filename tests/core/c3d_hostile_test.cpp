// C3D files built to lie: counts from parameters (stored as floats, beyond 16 bits), frame counts
// with no data behind them, string parameters whose dimensions multiply to billions of empty
// names. Each must be a FormatError naming the file and the parameter, or be read with storage
// bounded by the file, never an allocation the file cannot back. Then our own files cut short,
// with lying counts and with random bytes overwritten.
#include <limits>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/log.h"
#include "tests/core/c3d_builder.h"
#include "tests/core/c3d_test_files.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

using test::C3dFile;
using test::C3dFloat;
using test::C3dInt16;

using test::Bytes;
using test::DecodeC3d;
using test::MakeFullC3dTake;
using test::RawFile;

// The error names the file and every word in `words` (the parameter, the rule).
void ExpectRefused(const std::string& bytes, const std::vector<std::string>& words) {
  try {
    const core::Take take = ParseC3d(Bytes(bytes), "hostile.c3d");
    ADD_FAILURE() << "accepted: " << take.frame_count() << " frames, " << take.marker_count() << " markers, "
                  << take.analog.size() << " channels";
  } catch (const FormatError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("hostile.c3d"), std::string::npos) << message;
    for (const auto& word : words) EXPECT_NE(message.find(word), std::string::npos) << word << " in: " << message;
  }
}

// A C3D with no frames whose POINT or ANALOG group says how many points/channels there are.
C3dFile NoFrames() {
  C3dFile file;
  file.first_frame = 1;
  file.last_frame = 0;
  file.parameters = {C3dFloat("POINT", "SCALE", -1.0f), C3dFloat("POINT", "RATE", 100.0f)};
  return file;
}

TEST(C3dHostile, PointCountStoredAsAHugeFloatIsRefused) {
  for (const float used : {2e7f, 1e8f, 65536.0f}) {
    C3dFile file = NoFrames();
    file.parameters.push_back(C3dFloat("POINT", "USED", used));
    ExpectRefused(file.Build(), {"POINT:USED", "65535"});
  }
}

TEST(C3dHostile, AnalogCountStoredAsAHugeFloatIsRefused) {
  C3dFile file = NoFrames();
  file.parameters.push_back(C3dFloat("ANALOG", "USED", 2e7f));
  file.parameters.push_back(C3dFloat("ANALOG", "RATE", 1000.0f));
  ExpectRefused(file.Build(), {"ANALOG:USED", "65535"});
}

TEST(C3dHostile, CountsThatAreNotWholeNumbersAreRefused) {
  for (const float used : {-1.0f, 2.5f, std::numeric_limits<float>::quiet_NaN()}) {
    C3dFile file = NoFrames();
    file.parameters.push_back(C3dFloat("POINT", "USED", used));
    ExpectRefused(file.Build(), {"POINT:USED", "whole number"});
  }
}

TEST(C3dHostile, CountsInRangeAreStillReadFromFloats) {
  // Some writers store POINT:USED as a float; a whole number in range is believed.
  C3dFile file = NoFrames();
  file.parameters.push_back(C3dFloat("POINT", "USED", 3.0f));
  const core::Take take = ParseC3d(Bytes(file.Build()), "float_used.c3d");
  EXPECT_EQ(take.marker_count(), 3);
  EXPECT_EQ(take.marker_names[2], "M3");
  EXPECT_EQ(take.frame_count(), 0);
}

// 2^31 frames from TRIAL's 32-bit fields, or POINT:LONG_FRAMES, and not a byte of data per frame:
// nothing in the file backs the count.
TEST(C3dHostile, FramesOfNoDataBeyondTheHeaderRangeAreRefused) {
  C3dFile trial = NoFrames();
  trial.last_frame = 65535;
  trial.parameters.push_back(C3dInt16("POINT", "USED", 0));
  trial.parameters.push_back(test::C3dField32("TRIAL", "ACTUAL_START_FIELD", 1));
  trial.parameters.push_back(test::C3dField32("TRIAL", "ACTUAL_END_FIELD", 0x80000000u));
  ExpectRefused(trial.Build(), {"TRIAL:ACTUAL_END_FIELD", "2147483648 frames", "no data"});

  C3dFile long_frames = NoFrames();
  long_frames.last_frame = 65535;
  long_frames.parameters.push_back(C3dFloat("POINT", "LONG_FRAMES", 2147483648.0f));
  ExpectRefused(long_frames.Build(), {"POINT:LONG_FRAMES", "2147483648 frames", "no data"});
}

TEST(C3dHostile, FramesOfNoDataWithinTheHeaderRangeAreRead) {
  C3dFile file = NoFrames();
  file.last_frame = 250;  // an events-only trial: frames, but nothing recorded per frame
  file.parameters.push_back(C3dInt16("POINT", "USED", 0));
  const core::Take take = ParseC3d(Bytes(file.Build()), "events_only.c3d");
  EXPECT_EQ(take.frame_count(), 250);
  EXPECT_EQ(take.marker_count(), 0);
  const core::Take back = ParseC3d(Bytes(SerializeC3d(take)), "again.c3d");
  EXPECT_EQ(back.frame_count(), 250);
}

TEST(C3dHostile, WriterRefusesFramesOfNoDataTheReaderWouldNotBelieve) {
  core::Take take({}, 70000, 100.0);
  try {
    SerializeC3d(take);
    ADD_FAILURE() << "written";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("70000 frames"), std::string::npos) << error.what();
  }
}

// A string parameter of length-0 strings stores no bytes whatever its other dimensions say;
// 255^4 empty labels must not become four billion strings.
TEST(C3dHostile, EmptyStringDimensionsDoNotMultiplyIntoMemory) {
  C3dFile file = NoFrames();
  file.parameters.push_back(C3dInt16("POINT", "USED", 2));
  file.parameters.push_back({"POINT", "LABELS", -1, {0, 255, 255, 255, 255}, {}});
  file.parameters.push_back({"ANALOG", "LABELS", -1, {0, 255, 255, 255}, {}});
  for (int part = 2; part <= 40; ++part)  // continuations, each as large
    file.parameters.push_back({"POINT", "LABELS" + std::to_string(part), -1, {0, 255, 255}, {}});
  const core::Take take = ParseC3d(Bytes(file.Build()), "empty_labels.c3d");
  EXPECT_EQ(take.marker_names, (std::vector<std::string>{"M1", "M2"}));
  EXPECT_TRUE(take.analog.empty());
}

// What a real file may carry at the most: 65535 points and channels of 0 frames stays a few MB.
TEST(C3dHostile, LargestCountsWithoutFramesStaySmall) {
  C3dFile file = NoFrames();
  file.parameters.push_back(C3dInt16("POINT", "USED", -1));  // 65535 read as unsigned
  file.parameters.push_back(C3dInt16("ANALOG", "USED", -1));
  file.parameters.push_back(C3dFloat("ANALOG", "RATE", 100.0f));
  const core::Take take = ParseC3d(Bytes(file.Build()), "wide.c3d");
  EXPECT_EQ(take.marker_count(), 65535);
  EXPECT_EQ(take.analog.size(), 65535u);
  EXPECT_EQ(take.frame_count(), 0);
}

// --- Our own files, corrupted -------------------------------------------------------------------
void ExpectFormatError(const std::string& bytes, const std::string& what) {
  try {
    ParseC3d(Bytes(bytes), "broken.c3d");
    ADD_FAILURE() << what << ": accepted";
  } catch (const FormatError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("broken.c3d"), std::string::npos) << message;
    EXPECT_NE(message.find("byte"), std::string::npos) << message;
    EXPECT_TRUE(error.position().byte_offset.has_value());
  }
}

// Cut before its first complete frame a file is a FormatError; cut later, its complete frames are
// read and it is marked truncated (c3d_tracker_files_test has the numbers).
TEST(C3d, TruncationBeforeTheFirstFrameIsAFormatError) {
  auto rng = test::Rng(8);
  const std::string bytes = SerializeC3d(MakeFullC3dTake(rng, 30, 6));
  const RawFile raw = DecodeC3d(bytes);
  const std::size_t first_frame_end = 512 * (raw.Word(9) - 1) + 4 * (6 * 4 + 3 * 4);
  for (std::size_t cut = 0; cut < first_frame_end; cut += 512) ExpectFormatError(bytes.substr(0, cut), "cut " + std::to_string(cut));
  for (std::size_t cut : {std::size_t{1}, std::size_t{511}, first_frame_end - 1}) ExpectFormatError(bytes.substr(0, cut), "cut");
  const C3dReadResult partial = ParseC3dWithRepairs(Bytes(bytes.substr(0, first_frame_end + 4 * 144 + 100)), "cut.c3d");
  EXPECT_TRUE(partial.truncated);
  EXPECT_EQ(partial.take.frame_count(), 5);
}

TEST(C3d, LyingCountsAreFormatErrors) {
  auto rng = test::Rng(9);
  const std::string bytes = SerializeC3d(MakeFullC3dTake(rng, 20, 3));
  const RawFile raw = DecodeC3d(bytes);
  auto patch16 = [](std::string s, std::size_t at, std::uint16_t v) {
    s[at] = static_cast<char>(v & 0xff);
    s[at + 1] = static_cast<char>(v >> 8);
    return s;
  };
  const C3dReadResult stale = ParseC3dWithRepairs(Bytes(patch16(bytes, 8, 60000)), "stale.c3d");  // header word 5
  EXPECT_EQ(stale.take.frame_count(), 20);  // POINT:FRAMES and the data outvote it, with a warning
  EXPECT_EQ(stale.warnings.size(), 1u);
  ExpectFormatError(patch16(bytes, raw.Find("POINT", "USED")->data_at, 65000), "POINT:USED");  // huge marker count
  ExpectFormatError(patch16(bytes, raw.Find("ANALOG", "USED")->data_at, 9000), "ANALOG:USED");
  ExpectFormatError(patch16(bytes, raw.Find("POINT", "LABELS")->offset_at, 0x8000), "negative record offset");
  std::string bad_type = bytes;
  bad_type[raw.Find("POINT", "RATE")->offset_at + 2] = 3;
  ExpectFormatError(bad_type, "parameter type");
  std::string dims = bytes;  // dimensions promising more data than the file holds
  dims[raw.Find("POINT", "LABELS")->offset_at + 3] = 7;
  for (int d = 0; d < 7; ++d) dims[raw.Find("POINT", "LABELS")->offset_at + 4 + d] = static_cast<char>(255);
  ExpectFormatError(dims, "dimensions");
  std::string processor = bytes;
  processor[512 + 3] = 80;
  ExpectFormatError(processor, "processor");
  std::string key = bytes;
  key[1] = 0x51;
  ExpectFormatError(key, "key");
  ExpectFormatError("", "empty");
  ExpectFormatError(std::string(600, 'x'), "text");
}

TEST(C3d, RandomCorruptionNeverCrashes) {
  auto rng = test::Rng(10);
  const std::string bytes = SerializeC3d(MakeFullC3dTake(rng, 12, 4));
  std::uniform_int_distribution<std::size_t> where(0, 2048);  // header and parameters
  std::uniform_int_distribution<int> value(0, 255), count(1, 8);
  int accepted = 0, rejected = 0;
  const auto level = Log().level();
  Log().set_level(spdlog::level::off);  // corrupt group ids make the reader warn thousands of times
  for (int trial = 0; trial < 3000; ++trial) {
    std::string broken = bytes;
    for (int k = count(rng); k > 0; --k) broken[where(rng)] = static_cast<char>(value(rng));
    try {
      const core::Take take = ParseC3d(Bytes(broken), "fuzz.c3d");
      ++accepted;
      EXPECT_LE(take.positions.size() * 4, static_cast<Eigen::Index>(4 * broken.size()));
    } catch (const FormatError&) {
      ++rejected;
    }
  }
  Log().set_level(level);
  EXPECT_GT(accepted, 0);
  EXPECT_GT(rejected, 0);
}

}  // namespace
}  // namespace facecap::io

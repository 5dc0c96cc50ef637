// TRC reader and writer: the real Motion Analysis files, round trips, missing samples, units and
// the errors a user meets.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/trc.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

// Runs `parse` and checks it throws a FormatError at `line` whose message contains `needle`.
template <typename F>
void ExpectFormatError(F&& parse, std::uint64_t line, const std::string& needle) {
  try {
    parse();
    ADD_FAILURE() << "no FormatError thrown";
  } catch (const FormatError& error) {
    ASSERT_TRUE(error.position().line.has_value()) << error.what();
    EXPECT_EQ(*error.position().line, line) << error.what();
    EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
  }
}

const char* kHeader =
    "PathFileType\t4\t(X/Y/Z)\tsmall.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";

std::string Small(const std::string& units, const std::string& frames, const std::string& rows) {
  return std::string(kHeader) + "50.00\t50.00\t" + frames + "\t2\t" + units + "\t50.00\t1\t" + frames +
         "\nFrame#\tTime\tA\t\t\tB\t\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\n\n" + rows;
}

TEST(TrcReal, GaitHasNamedAndUnnamedMarkers) {
  FACECAP_REAL_FILE(path, "trc/Gait.trc");
  const core::Take take = ReadTrc(path);
  EXPECT_EQ(take.rate_hz, 100.0);
  EXPECT_EQ(take.frame_count(), 487);
  EXPECT_EQ(take.first_frame, 1);
  EXPECT_EQ(take.metadata.at("units"), "mm");
  EXPECT_EQ(take.metadata.at("num_markers"), "66");  // the header's (wrong) count, kept as a fact
  // 33 named markers, then unnamed ones that the rows carry up to column 317.
  ASSERT_EQ(take.marker_count(), 105);
  EXPECT_EQ(take.marker_names[0], "R.Shoulder");
  EXPECT_EQ(take.marker_names[32], "PX");
  EXPECT_EQ(take.marker_names[66], "M67");
  // Frame 1: R.Shoulder is missing (empty fields); marker 67 holds the first values of the row.
  EXPECT_FALSE(take.IsPresent(0, 0));
  EXPECT_EQ(take.flags(0, 0), 0);
  EXPECT_EQ(take.Position(0, 66).x(), 4012.05127f);
  EXPECT_EQ(take.Position(0, 66).y(), 112.96879f);
  EXPECT_EQ(take.Position(0, 66).z(), 1347.57288f);
  EXPECT_EQ(take.Position(0, 67).y(), -147.32408f);
  EXPECT_EQ(take.flags(0, 66), core::kMeasured);
  // Frame 195 is fully named.
  EXPECT_EQ(take.Position(194, 0).x(), 1374.63660f);
  EXPECT_EQ(take.Position(194, 32).z(), 1128.93250f);
  // The last frame.
  EXPECT_EQ(take.Position(486, 69).x(), -2727.10059f);
  EXPECT_EQ(take.Position(486, 76).y(), 234.83098f);
  EXPECT_FALSE(take.IsPresent(486, 0));
}

TEST(TrcReal, BalletReduced) {
  FACECAP_REAL_FILE(path, "trc/ballet_reduced.trc");
  const core::Take take = ReadTrc(path);
  EXPECT_EQ(take.rate_hz, 30.0);
  EXPECT_EQ(take.frame_count(), 100);
  EXPECT_EQ(take.first_frame, 1);
  ASSERT_EQ(take.marker_count(), 41);
  EXPECT_EQ(take.marker_names[0], "RFHD");
  EXPECT_EQ(take.marker_names[40], "LFHD");
  EXPECT_EQ(take.metadata.at("trc_file_name"), "FiLMBOX");
  EXPECT_EQ(take.Position(0, 0), Eigen::Vector3f(93.08053f, 1542.35255f, -121.98482f));
  // BTK's reference value; the file prints it with a trailing space.
  EXPECT_EQ(take.Position(82, 40).z(), -112.24601f);
  EXPECT_EQ(take.Position(99, 0), Eigen::Vector3f(-68.85837f, 1595.47900f, -80.09546f));
  EXPECT_EQ(take.PresentFraction(), 1.0);
}

TEST(TrcReal, EmptyAndTruncatedFilesNameTheLine) {
  FACECAP_REAL_FILE(empty, "trc/Empty.trc");
  FACECAP_REAL_FILE(truncated, "trc/Truncated.trc");
  try {
    ReadTrc(empty);
    ADD_FAILURE() << "Empty.trc was accepted";
  } catch (const FormatError& error) {
    EXPECT_EQ(error.path(), empty.string());
    EXPECT_EQ(error.position().line, 1u);
    EXPECT_NE(std::string(error.what()).find("empty"), std::string::npos) << error.what();
  }
  try {
    ReadTrc(truncated);
    ADD_FAILURE() << "Truncated.trc was accepted";
  } catch (const FormatError& error) {
    EXPECT_EQ(error.path(), truncated.string());
    EXPECT_EQ(error.position().line, 3u);  // the key line is there, its values are not
    EXPECT_NE(std::string(error.what()).find("values"), std::string::npos) << error.what();
  }
}

core::Take RandomTake(std::mt19937_64& rng, int markers, std::int64_t frames) {
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("Marker " + std::to_string(m));
  core::Take take(names, frames, 120.0);
  take.first_frame = 17;
  std::uniform_real_distribution<float> coordinate(-3000.0f, 3000.0f);
  std::bernoulli_distribution missing(0.1);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m) {
      if (missing(rng)) continue;
      take.Position(f, m) = Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng));
      take.flags(f, m) = core::kMeasured;
    }
  // The last marker is missing everywhere in the last frame: the row ends in empty fields.
  take.SetMissing(frames - 1, markers - 1);
  return take;
}

void ExpectSameSamples(const core::Take& a, const core::Take& b) {
  ASSERT_EQ(a.frame_count(), b.frame_count());
  ASSERT_EQ(a.marker_names, b.marker_names);
  EXPECT_EQ(a.rate_hz, b.rate_hz);
  EXPECT_EQ(a.first_frame, b.first_frame);
  for (std::int64_t f = 0; f < a.frame_count(); ++f)
    for (int m = 0; m < a.marker_count(); ++m) {
      ASSERT_EQ(a.IsPresent(f, m), b.IsPresent(f, m)) << "frame " << f << " marker " << m;
      EXPECT_EQ(a.flags(f, m), b.flags(f, m));
      if (a.IsPresent(f, m)) {
        ASSERT_EQ(a.Position(f, m), b.Position(f, m)) << "frame " << f << " marker " << m;
      }
    }
}

TEST(TrcRoundTrip, WriteThenReadIsExact) {
  auto rng = test::Rng(1);
  const core::Take take = RandomTake(rng, 7, 250);
  test::TempDir dir;
  WriteTrc(take, dir / "take.trc");
  const core::Take back = ReadTrc(dir / "take.trc");
  ExpectSameSamples(take, back);
  EXPECT_EQ(back.metadata.at("trc_file_name"), "take.trc");
  // And a second generation is byte-identical.
  EXPECT_EQ(SerializeTrc(back, "take.trc"), SerializeTrc(take, "take.trc"));
}

TEST(TrcRoundTrip, SniffRecognisesOurOutput) {
  auto rng = test::Rng(2);
  const std::string text = SerializeTrc(RandomTake(rng, 2, 3));
  EXPECT_TRUE(SniffTrc({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}));
  const std::string other = "NO_OF_FRAMES\t1\n";
  EXPECT_FALSE(SniffTrc({reinterpret_cast<const std::uint8_t*>(other.data()), other.size()}));
}

TEST(TrcParse, MissingSamplesEmptyShortAndNan) {
  const core::Take take = ParseTrc(Small("mm", "3",
                                         "1\t0.00\t1\t2\t3\t\t\t\t\n"
                                         "2\t0.02\t\t\t\t4\t5\t6\n"
                                         "3\t0.04\tNaN\tNaN\tNaN\n"),  // short row: B missing
                                   "missing.trc");
  ASSERT_EQ(take.marker_count(), 2);
  EXPECT_TRUE(take.IsPresent(0, 0));
  EXPECT_FALSE(take.IsPresent(0, 1));
  EXPECT_FALSE(take.IsPresent(1, 0));
  EXPECT_EQ(take.Position(1, 1), Eigen::Vector3f(4, 5, 6));
  EXPECT_FALSE(take.IsPresent(2, 0));
  EXPECT_FALSE(take.IsPresent(2, 1));
  EXPECT_EQ(take.residuals(2, 1), -1.0f);
  EXPECT_EQ(take.flags(1, 1), core::kMeasured);
  EXPECT_EQ(take.rate_hz, 50.0);
}

TEST(TrcParse, UnitsAreConvertedToMillimetres) {
  const core::Take metres = ParseTrc(Small("m", "1", "1\t0\t0.001\t-1.5\t2\t0.25\t0\t0\n"), "m.trc");
  EXPECT_EQ(metres.metadata.at("units"), "m");
  EXPECT_EQ(metres.point_unit, "mm");
  EXPECT_FLOAT_EQ(metres.Position(0, 0).x(), 1.0f);
  EXPECT_FLOAT_EQ(metres.Position(0, 0).y(), -1500.0f);
  EXPECT_FLOAT_EQ(metres.Position(0, 1).x(), 250.0f);
  EXPECT_TRUE(metres.IsPresent(0, 1));  // zeros are a position in TRC, not a gap
  const core::Take centimetres = ParseTrc(Small("cm", "1", "1\t0\t1.5\t2\t3\t4\t5\t6\n"), "cm.trc");
  EXPECT_FLOAT_EQ(centimetres.Position(0, 0).x(), 15.0f);
  ExpectFormatError([] { ParseTrc(Small("furlong", "1", "1\t0\t1\t2\t3\t4\t5\t6\n"), "u.trc"); }, 3, "Units");
}

TEST(TrcParse, WhitespaceSeparatedVariant) {
  const std::string text =
      "PathFileType 4 (X/Y/Z) spaces.trc\n"
      "DataRate CameraRate NumFrames NumMarkers Units\n"
      "60 60 2 2 mm\n"
      "Frame# Time A B\n"
      "X1 Y1 Z1 X2 Y2 Z2\n"
      "1 0.000 1.5 2.5 3.5 4 5 6\n"
      "2 0.017 7 8 9\n";
  const core::Take take = ParseTrc(text, "spaces.trc");
  ASSERT_EQ(take.marker_names, (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(take.rate_hz, 60.0);
  EXPECT_EQ(take.Position(0, 0), Eigen::Vector3f(1.5f, 2.5f, 3.5f));
  EXPECT_EQ(take.Position(1, 0), Eigen::Vector3f(7, 8, 9));
  EXPECT_FALSE(take.IsPresent(1, 1));
}

TEST(TrcParse, CrlfBomAndFirstFrame) {
  std::string text = "\xEF\xBB\xBF" + Small("mm", "2", "41\t0.8\t1\t2\t3\t4\t5\t6\n42\t0.82\t1\t2\t3\t4\t5\t6\n");
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const core::Take take = ParseTrc(crlf, "crlf.trc");
  EXPECT_EQ(take.first_frame, 41);
  EXPECT_EQ(take.frame_count(), 2);
  EXPECT_EQ(take.Position(1, 1), Eigen::Vector3f(4, 5, 6));
}

TEST(TrcParse, RateFromTimeWhenDataRateIsMissing) {
  const std::string text = std::string("PathFileType\t4\t(X/Y/Z)\tt.trc\nNumFrames\tNumMarkers\n3\t1\n") +
                           "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n1\t0.000\t1\t2\t3\n2\t0.005\t1\t2\t3\n3\t0.010\t1\t2\t3\n";
  EXPECT_EQ(ParseTrc(text, "t.trc").rate_hz, 200.0);
}

TEST(TrcErrors, GarbageNumberNamesLineAndField) {
  // Header lines 1–6 (including the blank line), rows from line 7.
  ExpectFormatError([] { ParseTrc(Small("mm", "2", "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.02\t1\tabc\t3\t4\t5\t6\n"), "g.trc"); },
                    8, "field 4");
  ExpectFormatError([] { ParseTrc(Small("mm", "1", "1\t0\t1,5\t2\t3\t4\t5\t6\n"), "c.trc"); }, 7, "decimal commas");
  ExpectFormatError([] { ParseTrc(Small("mm", "1", "1\t0\tinf\t2\t3\t4\t5\t6\n"), "i.trc"); }, 7, "finite");
}

TEST(TrcErrors, LyingNumFramesAndBrokenFrameNumbers) {
  ExpectFormatError([] { ParseTrc(Small("mm", "5", "1\t0\t1\t2\t3\t4\t5\t6\n"), "n.trc"); }, 3, "NumFrames");
  ExpectFormatError([] { ParseTrc(Small("mm", "2", "1\t0\t1\t2\t3\t4\t5\t6\n3\t0.04\t1\t2\t3\t4\t5\t6\n"), "f.trc"); },
                    8, "increase by one");
  ExpectFormatError([] { ParseTrc("PathFileType\t4\n", "short.trc"); }, 2, "key line");
  ExpectFormatError([] { ParseTrc("Frame#\tTime\n", "notrc.trc"); }, 1, "PathFileType");
}

TEST(TrcErrors, RaggedRowsCannotBlowUpMemory) {
  // One row 30000 markers wide, then many short rows: the matrix would be 40× the file.
  std::string rows = "1\t0" + std::string(89999, '\t') + "1\t2\t3\n";
  for (int f = 2; f <= 40; ++f) rows += std::to_string(f) + "\t0\n";
  ExpectFormatError([&] { ParseTrc(Small("mm", "40", rows), "ragged.trc"); }, 7, "too much");
}

}  // namespace
}  // namespace facecap::io

// Every text writer in core/io writes integers as integers: a take of 100,000 frames or 1,000,000
// markers (and rates of 100 kHz) is written with "100000", never "1e+05", and reads back.
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/annotation.h"
#include "core/error.h"
#include "core/fap_sequence.h"
#include "core/io/bas_partitur.h"
#include "core/io/fap_file.h"
#include "core/io/file_util.h"
#include "core/io/qtm_tsv.h"
#include "core/io/trc.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

// `frames` × `markers` at `rate_hz`, every sample present at a distinct position.
core::Take MakeTake(std::int64_t frames, int markers, double rate_hz) {
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(markers));
  for (int m = 0; m < markers; ++m) names.push_back("m" + std::to_string(m));
  core::Take take(std::move(names), frames, rate_hz);
  auto rng = test::Rng(static_cast<std::uint64_t>(frames * 7 + markers));
  std::uniform_real_distribution<float> coordinate(-500.0f, 500.0f);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m) {
      take.Position(f, m) = Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng));
      take.flags(f, m) = core::kMeasured;
    }
  return take;
}

void ExpectLine(const std::string& text, const std::string& line) {
  EXPECT_NE(text.find("\n" + line + "\n"), std::string::npos) << line;
}

void ExpectNoExponent(const std::string& head) { EXPECT_EQ(head.find("e+"), std::string::npos) << head; }

TEST(TextWriters, WholeNumbersHaveNoExponent) {
  EXPECT_EQ(FormatDouble(1e5), "100000");
  EXPECT_EQ(FormatDouble(1e6), "1000000");
  EXPECT_EQ(FormatDouble(-2e7), "-20000000");
  EXPECT_EQ(FormatFloat(1e5f), "100000");
  EXPECT_EQ(FormatDouble(1e14), "100000000000000");
  EXPECT_EQ(FormatDouble(0.5), "0.5");      // fractions stay shortest
  EXPECT_EQ(FormatDouble(1e-7), "1e-07");
  EXPECT_EQ(FormatDouble(1e20), "1e+20");   // beyond 1e15 the exponent is shorter and exact
  double back = 0;
  ASSERT_TRUE(ParseDouble(FormatDouble(123456789012345.0), back));
  EXPECT_EQ(back, 123456789012345.0);
}

TEST(TextWriters, QtmTsvOf100000FramesRoundTrips) {
  const core::Take take = MakeTake(100000, 2, 100000.0);  // and a 100 kHz rate
  const std::string text = SerializeQtmTsv(take);
  ExpectLine(text, "NO_OF_FRAMES\t100000");
  ExpectLine(text, "FREQUENCY\t100000");
  ExpectNoExponent(text.substr(0, text.find("\nFrame\t")));
  const core::Take back = ParseQtmTsv(text, "big.tsv");
  EXPECT_EQ(back.frame_count(), 100000);
  EXPECT_EQ(back.rate_hz, 100000.0);
  EXPECT_TRUE(core::SamePositions(take, back));
}

TEST(TextWriters, QtmTsvOfAMillionMarkerNamesRoundTrips) {
  const core::Take take = MakeTake(1, 1000000, 100.0);
  const std::string text = SerializeQtmTsv(take);
  ExpectLine(text, "NO_OF_MARKERS\t1000000");
  const core::Take back = ParseQtmTsv(text, "wide.tsv");
  EXPECT_EQ(back.marker_count(), 1000000);
  EXPECT_EQ(back.marker_names.back(), "m999999");
  EXPECT_TRUE(core::SamePositions(take, back));
}

TEST(TextWriters, QtmAnalogTsvOf100000SamplesRoundTrips) {
  core::Take take = MakeTake(10, 1, 10.0);
  for (int c = 0; c < 2; ++c) {
    core::AnalogChannel channel{"ch" + std::to_string(c), "V", "", 100000.0, {}};
    for (int i = 0; i < 100000; ++i) channel.samples.push_back(static_cast<float>(i % 1000) * 0.001f);
    take.analog.push_back(channel);
  }
  const std::string analog = SerializeQtmAnalogTsv(take);
  ExpectNoExponent(analog.substr(0, analog.find("\nSAMPLE\t")));
  EXPECT_NE(analog.find("CHANNEL_SAMPLE_COUNTS\t100000\t100000\n"), std::string::npos);
  EXPECT_NE(analog.find("CHANNEL_FREQUENCIES\t100000\t100000\n"), std::string::npos);
  const auto channels = ParseQtmAnalogTsv(analog, "big_a.tsv");
  ASSERT_EQ(channels.size(), 2u);
  EXPECT_EQ(channels[1].samples, take.analog[1].samples);
  EXPECT_EQ(channels[1].rate_hz, 100000.0);
  // Through files: the 3D export names its analog half in its header.
  test::TempDir dir;
  WriteQtmTsv(take, dir / "big.tsv");
  ExpectLine(test::ReadText(dir / "big.tsv"), "ANALOG_FREQUENCY\t100000");
  const core::Take back = ReadQtmTsv(dir / "big.tsv");
  ASSERT_EQ(back.analog.size(), 2u);
  EXPECT_EQ(back.analog[0].samples.size(), 100000u);
}

TEST(TextWriters, TrcOf100000FramesAndAMillionMarkersRoundTrips) {
  core::Take take = MakeTake(100000, 2, 100000.0);
  take.metadata["orig_num_frames"] = "100000";
  take.metadata["orig_data_start_frame"] = "100000";
  std::string text = SerializeTrc(take);
  const std::string header = text.substr(0, text.find("\nFrame#"));
  ExpectNoExponent(header);
  EXPECT_NE(header.find("\n100000\t100000\t100000\t2\tmm\t100000\t100000\t100000"), std::string::npos) << header;
  core::Take back = ParseTrc(text, "big.trc");
  EXPECT_EQ(back.frame_count(), 100000);
  EXPECT_EQ(back.rate_hz, 100000.0);
  EXPECT_TRUE(core::SamePositions(take, back));

  const core::Take wide = MakeTake(1, 1000000, 100.0);
  text = SerializeTrc(wide);
  ExpectNoExponent(text.substr(0, text.find("\nFrame#")));
  back = ParseTrc(text, "wide.trc");
  EXPECT_EQ(back.marker_count(), 1000000);
  EXPECT_TRUE(core::SamePositions(wide, back));
}

TEST(TextWriters, FapFrameCountsAndBasRatesAreWholeNumbers) {
  core::FapSequence faps(100000, 10000.0);  // the .fap reader's highest rate
  faps.Set(1, 3, 12.0);
  const std::string fap = SerializeFap(faps);
  EXPECT_EQ(fap.rfind("2.1 facecap 10000 100000\n", 0), 0u) << fap.substr(0, 40);
  const core::FapSequence back = ParseFap(fap, "long.fap");
  EXPECT_EQ(back.fps, 10000.0);
  EXPECT_EQ(back.frame_count(), 100000);

  core::Annotation annotation;
  annotation.start_s = 0.0;
  annotation.end_s = 1.0;
  core::LabelTier phones;
  phones.name = "phones";
  phones.kind = core::TierKind::kInterval;
  phones.start_s = 0.0;
  phones.end_s = 1.0;
  phones.intervals = {{0.0, 0.5, "a"}, {0.5, 1.0, "b"}};
  annotation.tiers.push_back(phones);
  const std::string bas = SerializeBasPartitur(annotation, 100000.0);
  EXPECT_NE(bas.find("\nSAM: 100000\n"), std::string::npos) << bas;
  EXPECT_EQ(ParseBasPartitur(bas, "fast.par").tiers.front().intervals.size(), 2u);
}

}  // namespace
}  // namespace facecap::io

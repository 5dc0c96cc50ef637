// QTM TSV 3D and analog exports: header variants, the missing rule, events, analog siblings, round
// trips and the errors a user meets.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/qtm_tsv.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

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

std::string WithCrlf(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '\n' ? std::string("\r\n") : std::string(1, c);
  return out;
}

// What QTM 2.x writes with every option on (FILE_VERSION 2 header, column header).
const std::string kFull =
    "FILE_VERSION\t2.0.0\n"
    "NO_OF_FRAMES\t3\n"
    "NO_OF_CAMERAS\t8\n"
    "NO_OF_MARKERS\t2\n"
    "FREQUENCY\t200\n"
    "NO_OF_ANALOG\t0\n"
    "ANALOG_FREQUENCY\t0\n"
    "DESCRIPTION\t--\n"
    "TIME_STAMP\t2019-11-28, 13:43:42.715\t1476252.89504471\n"
    "DATA_INCLUDED\t3D\n"
    "EVENT\tJaw open\t706\t3.53\n"
    "MARKER_NAMES\tnose\tchin\n"
    "TRAJECTORY_TYPES\tMeasured\tGap-filled\n"
    "Frame\tTime\tnose X\tnose Y\tnose Z\tchin X\tchin Y\tchin Z\n"
    "705\t3.52000\t100.125\t-20.5\t1500.000\t0.000\t0.000\t0.000\n"
    "706\t3.52500\t101.125\t-21.5\t1501.000\t10.0\t0.0\t-5.5\n"
    "707\t3.53000\t102.125\t-22.5\t1502.000\t11.0\t0.0\t-6.5\n";

TEST(QtmTsvParse, FullVersion2Header) {
  const core::Take take = ParseQtmTsv(kFull, "full.tsv");
  ASSERT_EQ(take.marker_names, (std::vector<std::string>{"nose", "chin"}));
  EXPECT_EQ(take.frame_count(), 3);
  EXPECT_EQ(take.rate_hz, 200.0);
  EXPECT_EQ(take.first_frame, 705);
  EXPECT_EQ(take.Position(0, 0), Eigen::Vector3f(100.125f, -20.5f, 1500.0f));
  EXPECT_EQ(take.Position(2, 1), Eigen::Vector3f(11.0f, 0.0f, -6.5f));
  EXPECT_EQ(take.metadata.at("file_version"), "2.0.0");
  EXPECT_EQ(take.metadata.at("no_of_cameras"), "8");
  EXPECT_EQ(take.metadata.at("description"), "--");
  EXPECT_EQ(take.metadata.at("time_stamp"), "2019-11-28, 13:43:42.715");
  EXPECT_EQ(take.metadata.at("time_stamp_s"), "1476252.89504471");
  EXPECT_EQ(take.metadata.at("data_included"), "3D");
  EXPECT_EQ(take.metadata.at("trajectory_types"), "Measured\tGap-filled");
  // Events: seconds from the first frame (the file's 3.53 s minus the first row's 3.52 s).
  ASSERT_EQ(take.events.size(), 1u);
  EXPECT_EQ(take.events[0].name, "Jaw open");
  EXPECT_NEAR(take.events[0].time_s, 0.01, 1e-12);
  // TRAJECTORY_TYPES: chin is gap-filled, so its present samples are flagged filled.
  EXPECT_EQ(take.flags(0, 0), core::kMeasured);
  EXPECT_EQ(take.flags(1, 1), core::kFilled);
}

TEST(QtmTsvParse, ZeroTripletsAreMissingButSingleZerosAreNot) {
  const core::Take take = ParseQtmTsv(kFull, "full.tsv");
  EXPECT_FALSE(take.IsPresent(0, 1));
  EXPECT_TRUE(std::isnan(take.positions(0, 4)));
  EXPECT_EQ(take.residuals(0, 1), -1.0f);
  EXPECT_EQ(take.flags(0, 1), 0);
  EXPECT_TRUE(take.IsPresent(1, 1));  // (10, 0, −5.5) has zeros but is a position
}

TEST(QtmTsvParse, Version1MinimalHeaderWithoutFrameAndTime) {
  const std::string text =
      "NO_OF_FRAMES\t2\nNO_OF_CAMERAS\t4\nNO_OF_MARKERS\t2\nFREQUENCY\t120\nMARKER_NAMES\ta\tb\n"
      "1.5\t2.5\t3.5\t4\t5\t6\n"
      "7\t8\t9\t0\t0\t0\n";
  const core::Take take = ParseQtmTsv(text, "v1.tsv");
  EXPECT_EQ(take.first_frame, 1);
  EXPECT_EQ(take.rate_hz, 120.0);
  EXPECT_EQ(take.Position(0, 0), Eigen::Vector3f(1.5f, 2.5f, 3.5f));
  EXPECT_EQ(take.Position(1, 0), Eigen::Vector3f(7, 8, 9));
  EXPECT_FALSE(take.IsPresent(1, 1));
  EXPECT_EQ(take.metadata.count("file_version"), 0u);
}

TEST(QtmTsvParse, NoHeaderAtAllGeneratesNamesAndRateFromTime) {
  const core::Take take = ParseQtmTsv("1\t0.00\t1\t2\t3\n2\t0.01\t4\t5\t6\n3\t0.02\t7\t8\t9\n", "bare.tsv");
  ASSERT_EQ(take.marker_names, (std::vector<std::string>{"M1"}));
  EXPECT_EQ(take.rate_hz, 100.0);
  EXPECT_EQ(take.Position(2, 0), Eigen::Vector3f(7, 8, 9));
  // Without Time and FREQUENCY the rate is unknowable.
  ExpectFormatError([] { ParseQtmTsv("1\t2\t3\n4\t5\t6\n", "norate.tsv"); }, 1, "FREQUENCY");
}

TEST(QtmTsvParse, NamesFromColumnHeaderAndTypeColumnsSkipped) {
  const std::string text =
      "NO_OF_FRAMES\t1\nFREQUENCY\t100\n"
      "Frame\tTime\tLEar X\tLEar Y\tLEar Z\tLEar Type\tREar X\tREar Y\tREar Z\tREar Type\t\n"
      "1\t0\t1\t2\t3\tMeasured\t4\t5\t6\tGap-filled\t\n";
  const core::Take take = ParseQtmTsv(text, "types.tsv");
  ASSERT_EQ(take.marker_names, (std::vector<std::string>{"LEar", "REar"}));
  EXPECT_EQ(take.Position(0, 1), Eigen::Vector3f(4, 5, 6));
}

TEST(QtmTsvParse, CrlfAndBomGiveTheSameTake) {
  const core::Take plain = ParseQtmTsv(kFull, "lf.tsv");
  const core::Take crlf = ParseQtmTsv("\xEF\xBB\xBF" + WithCrlf(kFull), "crlf.tsv");
  EXPECT_EQ(crlf.marker_names, plain.marker_names);
  EXPECT_EQ(crlf.first_frame, plain.first_frame);
  EXPECT_EQ(crlf.metadata, plain.metadata);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(crlf.positions(2, i), plain.positions(2, i));
  EXPECT_EQ(crlf.flags, plain.flags);
}

TEST(QtmTsvParse, NanIsMissingInfIsAnError) {
  const std::string head = "FREQUENCY\t100\nMARKER_NAMES\ta\tb\n";
  const core::Take take = ParseQtmTsv(head + "1\t2\t3\tNaN\tNaN\tNaN\n", "nan.tsv");
  EXPECT_TRUE(take.IsPresent(0, 0));
  EXPECT_FALSE(take.IsPresent(0, 1));
  ExpectFormatError([&] { ParseQtmTsv(head + "1\t2\t3\t4\t5\t6\n1\t2\tinf\t4\t5\t6\n", "inf.tsv"); }, 4, "finite");
}

TEST(QtmTsvErrors, GarbageNumberNamesLineAndField) {
  const std::string head = "FREQUENCY\t100\nMARKER_NAMES\ta\n";
  ExpectFormatError([&] { ParseQtmTsv(head + "1\t2\t3\n1\tx2\t3\n", "garbage.tsv"); }, 4, "field 2");
  ExpectFormatError([&] { ParseQtmTsv(head + "1,5\t2,5\t3,5\n", "comma.tsv"); }, 3, "decimal commas");
}

TEST(QtmTsvErrors, WrongFieldCountAndTruncatedRow) {
  ExpectFormatError([] { ParseQtmTsv(kFull + "708\t3.535\t1\t2\t3\t4\n", "short.tsv"); }, 18, "8 fields; got 6");
  ExpectFormatError([] { ParseQtmTsv(kFull + "708\t3.535\t1\t2\t3\t4\t5\t6\t7\n", "long.tsv"); }, 18, "8 fields");
  // The export was cut in the middle of its last row.
  const std::string cut = kFull.substr(0, kFull.size() - 12);
  ExpectFormatError([&] { ParseQtmTsv(cut, "cut.tsv"); }, 17, "fields");
  ExpectFormatError([] { ParseQtmTsv("FREQUENCY\t1\nMARKER_NAMES\ta\tb\n1\t2\t3\t4\n", "n.tsv"); }, 3, "6 fields");
}

TEST(QtmTsvErrors, LyingCountsAreErrorsNotAllocations) {
  std::string more = kFull;
  more.replace(more.find("NO_OF_FRAMES\t3"), 14, "NO_OF_FRAMES\t4000000000");
  ExpectFormatError([&] { ParseQtmTsv(more, "frames.tsv"); }, 2, "NO_OF_FRAMES");
  std::string fewer = kFull;
  fewer.replace(fewer.find("NO_OF_FRAMES\t3"), 14, "NO_OF_FRAMES\t2");
  ExpectFormatError([&] { ParseQtmTsv(fewer, "fewer.tsv"); }, 2, "holds 3");
  ExpectFormatError([] { ParseQtmTsv("NO_OF_MARKERS\t2000000000\nFREQUENCY\t1\n1\t2\t3\n", "m.tsv"); }, 3, "NO_OF_MARKERS");
  ExpectFormatError([] { ParseQtmTsv("NO_OF_MARKERS\t3\nMARKER_NAMES\ta\n1\t2\t3\n", "m.tsv"); }, 2, "3 marker names");
}

TEST(QtmTsvErrors, FrameNumbersMustBeConsecutive) {
  std::string text = kFull;
  text.replace(text.find("707\t"), 4, "709\t");
  ExpectFormatError([&] { ParseQtmTsv(text, "gap.tsv"); }, 17, "increase by one");
}

TEST(QtmTsvErrors, AnalogFileReadAs3dSaysSo) {
  ExpectFormatError([] { ParseQtmTsv("TOT_NO_OF_CHAN\t1\nCHANNEL_NAMES\ta\n1\n", "x_a.tsv"); }, 1, "analog");
}

// Two channels at 2 kHz and 1 kHz: the slower one leaves its trailing fields empty.
const std::string kAnalog =
    "TOT_NO_OF_CHAN\t2\nNO_OF_CALC_CHAN\t0\nTIME_STAMP\t2019-11-28, 13:43:42.715\t1476252.8\n"
    "DESCRIPTION\t--\nDATA_INCLUDED\tAnalog\nCHANNEL_NAMES\tMic\tSync\nCHANNEL_GAIN\t1\t1\n"
    "CHANNEL_FREQUENCIES\t2000\t1000\nCHANNEL_SAMPLE_COUNTS\t4\t2\n"
    "SAMPLE\tTIME\tMic\tSync\n"
    "1\t0.0000\t0.5\t-1.25\n2\t0.0005\t0.25\t1.5\n3\t0.0010\t-0.125\t\n4\t0.0015\t1e-3\t\n";

TEST(QtmAnalogTsv, ChannelsWithDifferentRates) {
  const auto channels = ParseQtmAnalogTsv(kAnalog, "take_a.tsv");
  ASSERT_EQ(channels.size(), 2u);
  EXPECT_EQ(channels[0].name, "Mic");
  EXPECT_EQ(channels[0].rate_hz, 2000.0);
  EXPECT_EQ(channels[0].samples, (std::vector<float>{0.5f, 0.25f, -0.125f, 1e-3f}));
  EXPECT_EQ(channels[1].name, "Sync");
  EXPECT_EQ(channels[1].rate_hz, 1000.0);
  EXPECT_EQ(channels[1].samples, (std::vector<float>{-1.25f, 1.5f}));
}

TEST(QtmAnalogTsv, LyingCountsAndHolesAreErrors) {
  std::string lying = kAnalog;
  lying.replace(lying.find("COUNTS\t4\t2"), 10, "COUNTS\t9\t2");
  ExpectFormatError([&] { ParseQtmAnalogTsv(lying, "l_a.tsv"); }, 9, "CHANNEL_SAMPLE_COUNTS");
  ExpectFormatError([] { ParseQtmAnalogTsv(kAnalog + "5\t0.002\t1\t3\n", "h_a.tsv"); }, 15, "after the end");
  ExpectFormatError([] { ParseQtmAnalogTsv(kAnalog + "5\t0.002\tzz\n", "z_a.tsv"); }, 15, "field 3");
  ExpectFormatError([] { ParseQtmAnalogTsv("TOT_NO_OF_CHAN\t3\nCHANNEL_NAMES\ta\n", "c_a.tsv"); }, 1, "TOT_NO_OF_CHAN");
}

core::Take RandomTake(std::mt19937_64& rng) {
  std::vector<std::string> names = {"forehead", "nose tip", "upper lip", "chin"};
  core::Take take(names, 300, 200.0);
  take.first_frame = 1234;
  std::uniform_real_distribution<float> coordinate(-2000.0f, 2000.0f);
  std::bernoulli_distribution missing(0.15);
  for (std::int64_t f = 0; f < take.frame_count(); ++f)
    for (int m = 0; m < take.marker_count(); ++m) {
      if (missing(rng)) continue;
      take.Position(f, m) = Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng));
      take.flags(f, m) = core::kMeasured;
    }
  take.events.push_back({"start", 0.25, "", ""});
  take.events.push_back({"jaw\topen", 1.0, "", ""});  // a tab in a name must not split the field
  take.metadata["description"] = "round trip";
  take.metadata["no_of_cameras"] = "12";
  for (double rate : {2000.0, 500.0}) {
    core::AnalogChannel channel;
    channel.name = "ch " + std::to_string(static_cast<int>(rate));
    channel.rate_hz = rate;
    std::normal_distribution<float> value(0.0f, 2.0f);
    for (int i = 0; i < static_cast<int>(rate * 1.5); ++i) channel.samples.push_back(value(rng));
    take.analog.push_back(std::move(channel));
  }
  return take;
}

TEST(QtmTsvRoundTrip, WriteThenReadIsExactWithAnalogSibling) {
  auto rng = test::Rng(7);
  const core::Take take = RandomTake(rng);
  test::TempDir dir;
  WriteQtmTsv(take, dir / "session.tsv");
  ASSERT_TRUE(std::filesystem::exists(dir / "session_a.tsv"));
  const core::Take back = ReadQtmTsv(dir / "session.tsv");
  ASSERT_EQ(back.marker_names, take.marker_names);
  ASSERT_EQ(back.frame_count(), take.frame_count());
  EXPECT_EQ(back.first_frame, 1234);
  EXPECT_EQ(back.rate_hz, 200.0);
  for (std::int64_t f = 0; f < take.frame_count(); ++f)
    for (int m = 0; m < take.marker_count(); ++m) {
      ASSERT_EQ(back.IsPresent(f, m), take.IsPresent(f, m)) << f << " " << m;
      EXPECT_EQ(back.flags(f, m), take.flags(f, m));
      if (take.IsPresent(f, m)) {
        ASSERT_EQ(back.Position(f, m), take.Position(f, m)) << f << " " << m;
      }
    }
  ASSERT_EQ(back.events.size(), 2u);
  EXPECT_NEAR(back.events[0].time_s, 0.25, 1e-12);
  EXPECT_EQ(back.events[1].name, "jaw open");
  EXPECT_NEAR(back.events[1].time_s, 1.0, 1e-12);
  EXPECT_EQ(back.metadata.at("description"), "round trip");
  EXPECT_EQ(back.metadata.at("no_of_cameras"), "12");
  ASSERT_EQ(back.analog.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(back.analog[c].name, take.analog[c].name);
    EXPECT_EQ(back.analog[c].rate_hz, take.analog[c].rate_hz);
    EXPECT_EQ(back.analog[c].samples, take.analog[c].samples);
  }
  // Serialising what we read gives the same bytes: nothing drifts over generations.
  EXPECT_EQ(SerializeQtmTsv(back), SerializeQtmTsv(take));
}

TEST(QtmTsvRoundTrip, NoSiblingMeansNoAnalog) {
  auto rng = test::Rng(8);
  core::Take take = RandomTake(rng);
  take.analog.clear();
  test::TempDir dir;
  WriteQtmTsv(take, dir / "plain.tsv");
  EXPECT_FALSE(std::filesystem::exists(dir / "plain_a.tsv"));
  EXPECT_TRUE(ReadQtmTsv(dir / "plain.tsv").analog.empty());
}

TEST(QtmTsvSniff, RecognisesHeadersNotOtherText) {
  const auto sniff = [](const std::string& text) {
    return SniffQtmTsv({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
  };
  EXPECT_TRUE(sniff(kFull));
  EXPECT_TRUE(sniff("\xEF\xBB\xBFNO_OF_FRAMES\t10\n"));
  EXPECT_FALSE(sniff("PathFileType\t4\n"));
  EXPECT_FALSE(sniff("1\t2\t3\n"));
}

}  // namespace
}  // namespace facecap::io

// Praat TextGrid: real files from Praat, ELAN and praatIO; the three text styles byte for byte;
// encodings; tolerance and errors; and a peer test against the praat binary itself.
#include "core/io/textgrid.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid_tiers.h"
#include "tests/test_support.h"

#include "tests/core/textgrid_test_support.h"

namespace facecap {
namespace {

using namespace textgrid_test;

// ---------------------------------------------------------------------------------------------
// Real files

TEST(TextGridReal, PraatSamplesInAllThreeStylesGiveTheSameGrid) {
  FACECAP_REAL_FILE(long_path, "textgrid/sample_long.TextGrid");
  FACECAP_REAL_FILE(short_path, "textgrid/sample_short.TextGrid");
  FACECAP_REAL_FILE(chrono_path, "textgrid/sample_chrono.TextGrid");
  const Annotation grid = ReadReal(long_path);
  EXPECT_EQ(grid.start_s, 0.0);
  EXPECT_EQ(grid.end_s, 1.5);
  ASSERT_EQ(grid.tiers.size(), 3u);
  EXPECT_EQ(grid.tiers[0].name, "phones");
  EXPECT_EQ(grid.tiers[0].kind, TierKind::kInterval);
  ASSERT_EQ(grid.tiers[0].intervals.size(), 3u);
  EXPECT_EQ(grid.tiers[0].intervals[0].label, "");
  EXPECT_EQ(grid.tiers[0].intervals[1].start_s, 0.3);
  EXPECT_EQ(grid.tiers[0].intervals[1].end_s, 0.72);
  EXPECT_EQ(grid.tiers[0].intervals[1].label, "a");
  EXPECT_EQ(grid.tiers[0].intervals[2].label, "sx \"q\"");
  EXPECT_EQ(grid.tiers[0].intervals[2].end_s, 1.5);
  EXPECT_EQ(grid.tiers[1].name, "words");
  ASSERT_EQ(grid.tiers[1].intervals.size(), 1u);
  EXPECT_EQ(grid.tiers[2].name, "events");
  EXPECT_EQ(grid.tiers[2].kind, TierKind::kPoint);
  ASSERT_EQ(grid.tiers[2].points.size(), 1u);
  EXPECT_EQ(grid.tiers[2].points[0].time_s, 0.5);
  EXPECT_EQ(grid.tiers[2].points[0].label, "click");
  ExpectSame(grid, ReadReal(short_path));
  ExpectSame(grid, ReadReal(chrono_path));
}

TEST(TextGridReal, WritingASampleInItsStyleReproducesPraatsBytes) {
  const std::pair<const char*, TextGridStyle> cases[] = {{"textgrid/sample_long.TextGrid", TextGridStyle::kLong},
                                                         {"textgrid/sample_short.TextGrid", TextGridStyle::kShort},
                                                         {"textgrid/sample_chrono.TextGrid", TextGridStyle::kChronological},
                                                         {"textgrid/sample_ipa.TextGrid", TextGridStyle::kLong}};
  for (const auto& [relative, style] : cases) {
    FACECAP_REAL_FILE(path, relative);
    SCOPED_TRACE(relative);
    EXPECT_EQ(io::SerializeTextGrid(ReadReal(path), style), io::ReadFileBytes(path));
  }
}

TEST(TextGridReal, IpaSampleIsUtf16BigEndianAndDecodesToUtf8) {
  FACECAP_REAL_FILE(path, "textgrid/sample_ipa.TextGrid");
  const std::string bytes = io::ReadFileBytes(path);
  io::TextEncoding encoding{};
  io::DecodeText(bytes, path.string(), &encoding);
  EXPECT_EQ(encoding, io::TextEncoding::kUtf16Be);
  const Annotation grid = ReadReal(path);
  ASSERT_EQ(grid.tiers.size(), 1u);
  ASSERT_EQ(grid.tiers[0].intervals.size(), 2u);
  EXPECT_EQ(grid.tiers[0].intervals[0].label, "\xC9\xA7");          // ɧ U+0267
  EXPECT_EQ(grid.tiers[0].intervals[1].label, "\xC3\xB8\xCB\x90");  // øː U+00F8 U+02D0
  EXPECT_EQ(grid.tiers[0].intervals[1].start_s, 0.4);
}

TEST(TextGridReal, PraatioShortFileWithCrlf) {
  FACECAP_REAL_FILE(path, "textgrid/mary.TextGrid");
  const Annotation grid = ReadReal(path);
  EXPECT_EQ(grid.end_s, 1.869687);
  ASSERT_EQ(grid.tiers.size(), 3u);
  EXPECT_EQ(grid.tiers[0].name, "phone");
  ASSERT_EQ(grid.tiers[0].intervals.size(), 16u);
  EXPECT_EQ(grid.tiers[0].intervals[1].label, "m");
  EXPECT_EQ(grid.tiers[0].intervals[1].start_s, 0.3154201182247563);
  EXPECT_EQ(grid.tiers[0].intervals[2].label, "\xC9\x99");  // ə
  EXPECT_EQ(grid.tiers[0].intervals[15].end_s, 1.869687);
  EXPECT_EQ(grid.tiers[1].name, "word");
  ASSERT_EQ(grid.tiers[1].intervals.size(), 6u);
  EXPECT_EQ(grid.tiers[1].intervals[1].label, "mary");
  EXPECT_EQ(grid.tiers[2].name, "pitch");
  EXPECT_EQ(grid.tiers[2].kind, TierKind::kPoint);
  ASSERT_EQ(grid.tiers[2].points.size(), 4u);
  EXPECT_EQ(grid.tiers[2].points[0].time_s, 0.5978689404359245);
  EXPECT_EQ(grid.tiers[2].points[0].label, "120");
  EXPECT_EQ(grid.tiers[2].points[3].label, "104");
}

TEST(TextGridReal, NegativeZeroReadsAsZero) {
  FACECAP_REAL_FILE(path, "textgrid/mary_with_negative_zero.TextGrid");
  FACECAP_REAL_FILE(plain, "textgrid/mary.TextGrid");
  const Annotation grid = ReadReal(path);
  EXPECT_EQ(grid.start_s, 0.0);
  EXPECT_TRUE(std::signbit(grid.tiers[0].intervals[0].start_s));  // kept as read, equal to 0
  ExpectSame(grid, ReadReal(plain));
  // Praat's %g formatting keeps the sign, as Praat 6.3 itself prints -0.
  const std::string text = io::DecodeText(io::SerializeTextGrid(grid, TextGridStyle::kShort), "x");
  EXPECT_NE(text.find("\n-0\n1.869687\n"), std::string::npos) << text;
}

TEST(TextGridReal, ConstrainedTierTimesStayPerTier) {
  FACECAP_REAL_FILE(path, "textgrid/mary_with_constrained_tier_times.TextGrid");
  const Annotation grid = ReadReal(path);
  EXPECT_EQ(grid.start_s, 0.0);
  EXPECT_EQ(grid.end_s, 1.869687);
  EXPECT_EQ(grid.tiers[0].start_s, 0.3154201182247563);
  EXPECT_EQ(grid.tiers[0].end_s, 1.5182538944627297);
  ASSERT_EQ(grid.tiers[0].intervals.size(), 14u);
  EXPECT_EQ(grid.tiers[0].intervals[0].label, "m");
  ASSERT_EQ(grid.tiers[1].intervals.size(), 4u);
  EXPECT_EQ(grid.tiers[1].intervals[3].label, "barrel");
}

TEST(TextGridReal, ElanWrittenLongFile) {
  FACECAP_REAL_FILE(path, "textgrid/bobby_phones_elan.TextGrid");
  FACECAP_REAL_FILE(praat_path, "textgrid/bobby_phones.TextGrid");
  const Annotation grid = ReadReal(path);  // "item[1]:" and "intervals [1]" without colons
  EXPECT_EQ(grid.end_s, 1.194625);
  ASSERT_EQ(grid.tiers.size(), 1u);
  EXPECT_EQ(grid.tiers[0].name, "phone");
  EXPECT_EQ(grid.tiers[0].end_s, 1.18979591837);
  ASSERT_EQ(grid.tiers[0].intervals.size(), 15u);
  EXPECT_EQ(grid.tiers[0].intervals[0].start_s, 0.0124716553288);
  EXPECT_EQ(grid.tiers[0].intervals[1].label, "B");
  EXPECT_EQ(grid.tiers[0].intervals[2].label, "AA1");
  const Annotation praat = ReadReal(praat_path);
  ASSERT_EQ(praat.tiers[0].intervals.size(), 15u);
  for (std::size_t i = 0; i < 15; ++i) EXPECT_EQ(grid.tiers[0].intervals[i].label, praat.tiers[0].intervals[i].label);
}

TEST(TextGridReal, DuplicateTierNamesAreAllKept) {
  FACECAP_REAL_FILE(path, "textgrid/all_tiers_have_the_same_name.TextGrid");
  const Annotation grid = ReadReal(path);
  ASSERT_EQ(grid.tiers.size(), 3u);
  for (const LabelTier& tier : grid.tiers) EXPECT_EQ(tier.name, "Mary");
  EXPECT_EQ(grid.tiers[0].intervals[1].label, "Mary");
  EXPECT_EQ(grid.tiers[1].intervals[1].label, "Maary");
  EXPECT_EQ(grid.tiers[2].intervals[1].label, "Bob");
  EXPECT_EQ(grid.FindTier("Mary"), &grid.tiers[0]);
}

TEST(TextGridReal, LongerFile) {
  FACECAP_REAL_FILE(path, "textgrid/textgrid_to_merge_longfile.TextGrid");
  const Annotation grid = ReadReal(path);
  EXPECT_EQ(grid.end_s, 10.0);
  ASSERT_EQ(grid.tiers.size(), 3u);
  EXPECT_EQ(grid.tiers[0].name, "bob");
  EXPECT_EQ(grid.tiers[0].intervals.size(), 8u);
  EXPECT_EQ(grid.tiers[0].intervals[1].label, "01a");
  EXPECT_EQ(grid.tiers[1].name, "mary");
  EXPECT_EQ(grid.tiers[1].intervals.size(), 7u);
  EXPECT_EQ(grid.tiers[2].name, "sarah");
  EXPECT_EQ(grid.tiers[2].intervals.back().end_s, 10.0);
}

TEST(TextGridReal, EveryRealFileRoundTripsThroughEveryStyle) {
  const auto root = test::RealDataDir();
  if (!root || !std::filesystem::is_directory(*root / "textgrid")) GTEST_SKIP() << "real data not found";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(*root / "textgrid")) {
    if (entry.path().extension() != ".TextGrid") continue;
    SCOPED_TRACE(entry.path().filename().string());
    const Annotation grid = ReadReal(entry.path());
    // Writing fills gaps (bobby_phones has one before its first interval), so compare to that.
    const Annotation covered = io::labels::CoverTiers(grid);
    for (TextGridStyle style : kStyles) ExpectSame(covered, io::ParseTextGrid(io::SerializeTextGrid(grid, style), "again"));
    ++files;
  }
  EXPECT_GE(files, 11);
}

// ---------------------------------------------------------------------------------------------
// Styles, encodings, tolerance

TEST(TextGridStyles, RandomGridsRoundTripExactlyAcrossStyles) {
  auto rng = test::Rng(1);
  for (int round = 0; round < 60; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const Annotation grid = RandomGrid(rng, round % 2 == 0);
    Annotation current = grid;
    // long → short → chronological → long, each read back before the next.
    for (TextGridStyle style : {TextGridStyle::kLong, TextGridStyle::kShort, TextGridStyle::kChronological, TextGridStyle::kLong}) {
      current = io::ParseTextGrid(io::SerializeTextGrid(current, style), "round");
      ExpectSame(grid, current);
    }
  }
}

TEST(TextGridStyles, AsciiIsUtf8AndNonAsciiIsUtf16BigEndianWithBom) {
  Annotation grid;
  grid.end_s = 1;
  grid.tiers.push_back({"phones", TierKind::kInterval, 0, 1, {{0, 1, "a"}}, {}});
  const std::string ascii = io::SerializeTextGrid(grid);
  EXPECT_TRUE(io::StartsWith(ascii, "File type = \"ooTextFile\"\n"));
  grid.tiers[0].intervals[0].label = "\xC9\x95";  // ɕ
  const std::string wide = io::SerializeTextGrid(grid);
  ASSERT_GE(wide.size(), 4u);
  EXPECT_EQ(wide.substr(0, 4), std::string("\xFE\xFF\x00\x46", 4));
  EXPECT_EQ(io::ParseTextGrid(wide, "wide").tiers[0].intervals[0].label, "\xC9\x95");
}

TEST(TextGridStyles, GapsAndEmptyTiersAreCoveredWithEmptyIntervals) {
  Annotation grid;
  grid.end_s = 2;
  grid.tiers.push_back({"phones", TierKind::kInterval, 0, 2, {{0.5, 1.0, "a"}, {1.25, 1.5, "b"}}, {}});
  grid.tiers.push_back({"empty", TierKind::kInterval, 0, 2, {}, {}});
  const Annotation back = io::ParseTextGrid(io::SerializeTextGrid(grid, TextGridStyle::kShort), "gaps");
  const auto& intervals = back.tiers[0].intervals;
  ASSERT_EQ(intervals.size(), 5u);
  EXPECT_EQ(intervals[0].start_s, 0.0);
  EXPECT_EQ(intervals[0].end_s, 0.5);
  EXPECT_EQ(intervals[0].label, "");
  EXPECT_EQ(intervals[2].start_s, 1.0);
  EXPECT_EQ(intervals[2].end_s, 1.25);
  EXPECT_EQ(intervals[4].end_s, 2.0);
  ASSERT_EQ(back.tiers[1].intervals.size(), 1u);
  EXPECT_EQ(back.tiers[1].intervals[0].end_s, 2.0);
}

TEST(TextGridStyles, NumbersAreFormattedLikePraat) {
  Annotation grid;
  grid.end_s = 1e20;
  grid.tiers.push_back({"t", TierKind::kPoint, 0, 1e20, {}, {{0.1 + 0.2, "a"}, {1.0 / 3.0, "b"}, {1e-5, "c"}, {2.5, "d"}}});
  std::sort(grid.tiers[0].points.begin(), grid.tiers[0].points.end(),
            [](const auto& a, const auto& b) { return a.time_s < b.time_s; });
  const std::string text = io::SerializeTextGrid(grid, TextGridStyle::kShort);
  EXPECT_NE(text.find("\n1e+20\n"), std::string::npos) << text;                  // as Praat 6.3 prints it
  EXPECT_NE(text.find("\n0.30000000000000004\n"), std::string::npos) << text;    // widened to 17 digits
  EXPECT_NE(text.find("\n0.3333333333333333\n"), std::string::npos) << text;     // 16 digits suffice
  EXPECT_NE(text.find("\n1e-05\n"), std::string::npos) << text;                  // %g exponent form
  EXPECT_NE(text.find("\n2.5\n"), std::string::npos) << text;
}

TEST(TextGridStyles, WriterRejectsWhatPraatCannotHold) {
  Annotation grid;
  grid.end_s = 1;
  grid.tiers.push_back({"p", TierKind::kInterval, 0, 1, {{0, 0.6, "a"}, {0.5, 1, "b"}}, {}});
  EXPECT_THROW(io::SerializeTextGrid(grid), Error);
  grid.tiers[0].intervals = {{0, std::nan(""), "a"}};
  EXPECT_THROW(io::SerializeTextGrid(grid), Error);
  grid.tiers[0] = {"p", TierKind::kPoint, 0, 1, {}, {{0.7, "a"}, {0.2, "b"}}};
  EXPECT_THROW(io::SerializeTextGrid(grid), Error);
}

std::string SampleText() {
  return "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0 \nxmax = 2 \ntiers? <exists> \nsize = 2 \n"
         "item []: \n    item [1]:\n        class = \"IntervalTier\" \n        name = \"phones\" \n        xmin = 0 \n"
         "        xmax = 2 \n        intervals: size = 3 \n        intervals [1]:\n            xmin = 0 \n"
         "            xmax = 0.5 \n            text = \"\" \n        intervals [2]:\n            xmin = 0.5 \n"
         "            xmax = 1.25 \n            text = \"\xC9\x95\xC3\xB8 \"\"x\"\"\" \n        intervals [3]:\n"
         "            xmin = 1.25 \n            xmax = 2 \n            text = \"two\nlines\" \n    item [2]:\n"
         "        class = \"TextTier\" \n        name = \"events\" \n        xmin = 0 \n        xmax = 2 \n"
         "        points: size = 1 \n        points [1]:\n            number = 0.75 \n            mark = \"\xCA\x82\" \n";
}

TEST(TextGridTolerance, FreeLayoutCommentsAndOldHeaders) {
  const std::string text =
      "File type = \"ooTextFile short\" Object class = \"TextGrid\" ! a comment \"not a string\n"
      "0 2 <exists> 1 \"IntervalTier\" \"p\" 0 2 2 intervals[1]: 0 1 text=\"a\" 1 2 \"b\"\n";
  const Annotation grid = io::ParseTextGrid(text, "free");
  ASSERT_EQ(grid.tiers.size(), 1u);
  ASSERT_EQ(grid.tiers[0].intervals.size(), 2u);
  EXPECT_EQ(grid.tiers[0].intervals[0].label, "a");
  EXPECT_EQ(grid.tiers[0].intervals[1].label, "b");
  const Annotation absent = io::ParseTextGrid("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0 1 <absent>\n", "x");
  EXPECT_TRUE(absent.tiers.empty());
  EXPECT_EQ(absent.end_s, 1.0);
}

TEST(TextGridTolerance, TinyOverlapIsRepairedLargerOverlapIsAnError) {
  const std::string head = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"p\"\n0\n1\n2\n";
  const Annotation grid = io::ParseTextGrid(head + "0\n0.5000000000001\n\"a\"\n0.5\n1\n\"b\"\n", "tiny");
  EXPECT_EQ(grid.tiers[0].intervals[1].start_s, 0.5000000000001);  // snapped to the previous end
  try {
    io::ParseTextGrid(head + "0\n0.6\n\"a\"\n0.5\n1\n\"b\"\n", "overlap.TextGrid");
    FAIL() << "no error";
  } catch (const FormatError& error) {
    EXPECT_EQ(error.position().line, 15u);
    EXPECT_NE(std::string(error.what()).find("interval 2 of tier 1 (\"p\") starts at 0.5"), std::string::npos) << error.what();
  }
  EXPECT_THROW(io::ParseTextGrid(head + "0.5\n0.2\n\"a\"\n0.5\n1\n\"b\"\n", "reversed"), FormatError);
}

// ---------------------------------------------------------------------------------------------
// Errors

void ExpectFormatError(const std::string& bytes, const std::string& needle, std::uint64_t line) {
  try {
    io::ParseTextGrid(bytes, "bad.TextGrid");
    ADD_FAILURE() << "no error for: " << bytes;
  } catch (const FormatError& error) {
    EXPECT_EQ(error.path(), "bad.TextGrid");
    EXPECT_EQ(error.position().line, line) << error.what();
    EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
  }
}

TEST(TextGridErrors, MessagesNameTheFieldTierAndLine) {
  const std::string head = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n1\n3\n";
  ExpectFormatError(head + "0\n0.2\n\"a\"\n0.2\n0.4\n\"b\"\n0.4\n\"c\"\n", "expected a number for the xmax of interval 3 of tier 1 (\"phones\"), found the string \"c\"", 19);
  ExpectFormatError(head + "0\n--undefined--\n", "expected a finite number for the xmax of interval 1", 13);
  ExpectFormatError(head + "0\ninf\n", "", 13);  // a word, not a number: then "a" is missing
  ExpectFormatError(head + "0\n-inf\n\"a\"\n", "expected a finite number", 13);
  ExpectFormatError(head + "0\n1x\n", "a number, found \"1x\"", 13);
  ExpectFormatError(head + "0\n1\n\"open", "closing '\"'", 14);
  ExpectFormatError(head + "0\n1\n\"a\"", "expected a number for the xmin of interval 2", 14);
  ExpectFormatError("File type = \"ooTextFile\"\nObject class = \"Pitch\"\n", "object class \"TextGrid\"", 2);
  ExpectFormatError("File type = \"ooBinaryFile\"\n", "binary TextGrid", 1);
  ExpectFormatError("", "no values", 1);
  ExpectFormatError("\n\n  \n", "no values", 1);
  ExpectFormatError("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<maybe>\n", "<exists> or <absent>", 5);
  ExpectFormatError("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<exists>\n1\n\"PitchTier\"\n", "\"IntervalTier\" or \"TextTier\"", 7);
  ExpectFormatError("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<exists>\n1.5\n", "whole number", 6);
  ExpectFormatError("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n2\n1\n<exists>\n0\n", "the TextGrid ends at 1", 3);
  ExpectFormatError("\"Praat chronological TextGrid text file\"\n0 1 ! x\n1\n\"TextTier\" \"e\" 0 1\n2 0.5 \"a\"\n", "tier number from 1 to 1", 5);
}

TEST(TextGridErrors, HugeCountsFailWithoutHugeAllocations) {
  const std::string head = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<exists>\n";
  ExpectFormatError(head + "999999999999\n", "expected a string for the class of tier 1", 6);
  ExpectFormatError(head + "1\n\"IntervalTier\"\n\"p\"\n0\n1\n999999999999\n0 1 \"a\"\n", "xmin of interval 2", 12);
  ExpectFormatError(head + "1\n\"IntervalTier\"\n\"p\"\n0\n1\n1e300\n", "whole number", 11);
}

// Cutting a file before any of its words must give a FormatError with name and line, never a
// partial grid (the long and short styles state every count up front).
TEST(TextGridErrors, TruncationBeforeEveryWordIsAnError) {
  Annotation grid = io::ParseTextGrid(SampleText(), "sample");
  for (TextGridStyle style : {TextGridStyle::kLong, TextGridStyle::kShort}) {
    const std::string text = io::DecodeText(io::SerializeTextGrid(grid, style), "x");
    int cuts = 0;
    for (std::size_t k = 0; k < text.size(); ++k) {
      if (k > 0 && !(std::isspace(static_cast<unsigned char>(text[k - 1])) && !std::isspace(static_cast<unsigned char>(text[k]))))
        continue;
      const std::string cut = text.substr(0, k);
      try {
        io::ParseTextGrid(cut, "cut.TextGrid");
        ADD_FAILURE() << "no error when cut at byte " << k;
      } catch (const FormatError& error) {
        EXPECT_EQ(error.path(), "cut.TextGrid");
        ASSERT_TRUE(error.position().line.has_value());
        EXPECT_GE(*error.position().line, 1u);
        EXPECT_NE(std::string(error.what()).find("cut.TextGrid:"), std::string::npos);
      }
      ++cuts;
    }
    EXPECT_GT(cuts, 30);
  }
  // The chronological style has no entry count: a cut between entries is a shorter valid grid,
  // a cut inside one is an error.
  const std::string chrono = io::DecodeText(io::SerializeTextGrid(grid, TextGridStyle::kChronological), "x");
  const std::size_t entry = chrono.find("\n2 0.75 ");
  ASSERT_NE(entry, std::string::npos);
  EXPECT_THROW(io::ParseTextGrid(chrono.substr(0, entry + 3), "cut"), FormatError);
  EXPECT_THROW(io::ParseTextGrid(chrono.substr(0, entry + 6), "cut"), FormatError);
  const Annotation shorter = io::ParseTextGrid(chrono.substr(0, chrono.find("\n\n! phones:\n1 1.25")), "cut");
  EXPECT_EQ(shorter.tiers[0].intervals.size(), 2u);
}

TEST(TextGridSniff, RecognisesAllStylesAndEncodings) {
  const auto sniff = [](const std::string& bytes) {
    return io::SniffTextGrid({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
  };
  const Annotation grid = io::ParseTextGrid(SampleText(), "sample");
  for (TextGridStyle style : kStyles) EXPECT_TRUE(sniff(io::SerializeTextGrid(grid, style)));
  EXPECT_TRUE(sniff(io::EncodeUtf16Le(SampleText(), true)));
  EXPECT_FALSE(sniff("0 100000 sil\n"));
  EXPECT_FALSE(sniff("{\"tiers\": []}"));
}

}  // namespace
}  // namespace facecap

// HTK label, MFA/praatio JSON and BAS Partitur: parsing, writing, round trips through the
// TextGrid styles (keeping what each target can hold) and errors.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/bas_partitur.h"
#include "core/io/htk_label.h"
#include "core/io/label_json.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid.h"
#include "tests/test_support.h"

namespace facecap {
namespace {

using core::Annotation;
using core::Interval;
using core::LabelTier;
using core::TierKind;

std::span<const std::uint8_t> Bytes(const std::string& text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

template <typename Parse>
void ExpectFormatError(Parse parse, const std::string& needle, std::optional<std::uint64_t> line = std::nullopt,
                       std::optional<std::uint64_t> byte = std::nullopt) {
  try {
    parse();
    ADD_FAILURE() << "no error (expected \"" << needle << "\")";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
    if (line) {
      EXPECT_EQ(error.position().line, line) << error.what();
    }
    if (byte) {
      EXPECT_EQ(error.position().byte_offset, byte) << error.what();
    }
  }
}

std::string RandomLabel(std::mt19937_64& rng) {
  static const std::vector<std::string> labels = {"", "", "a", "sil", "sx \"q\"", "\"", "two words", "\xC9\x95",
                                                  "\xCA\x82", "\xC3\xB8", "'x'", "back\\slash", "#"};
  return labels[rng() % labels.size()];
}

// Contiguous interval tiers (and one point tier) with the awkward labels every format must carry.
Annotation RandomAnnotation(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Annotation annotation;
  annotation.end_s = 1.0 + 2.0 * unit(rng);
  for (const char* name : {"words", "phones", "events"}) {
    LabelTier tier{name, TierKind::kInterval, 0.0, annotation.end_s, {}, {}};
    std::vector<double> times;
    for (int k = static_cast<int>(rng() % 10); k > 0; --k) times.push_back(annotation.end_s * unit(rng));
    std::sort(times.begin(), times.end());
    if (std::string(name) == "events") {
      tier.kind = TierKind::kPoint;
      for (double time : times) tier.points.push_back({time, RandomLabel(rng)});
    } else {
      double previous = 0.0;
      times.push_back(annotation.end_s);
      for (double time : times) {
        if (time <= previous + 1e-3) continue;  // keep intervals longer than a sample or an HTK unit
        tier.intervals.push_back({previous, time, RandomLabel(rng)});
        previous = time;
      }
      if (previous < annotation.end_s) tier.intervals.back().end_s = annotation.end_s;
    }
    annotation.tiers.push_back(std::move(tier));
  }
  return annotation;
}

void ExpectSameTier(const LabelTier& a, const LabelTier& b, double tolerance = 0.0) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.kind, b.kind);
  ASSERT_EQ(a.intervals.size(), b.intervals.size());
  for (std::size_t i = 0; i < a.intervals.size(); ++i) {
    EXPECT_NEAR(a.intervals[i].start_s, b.intervals[i].start_s, tolerance) << i;
    EXPECT_NEAR(a.intervals[i].end_s, b.intervals[i].end_s, tolerance) << i;
    EXPECT_EQ(a.intervals[i].label, b.intervals[i].label) << i;
  }
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_NEAR(a.points[i].time_s, b.points[i].time_s, tolerance) << i;
    EXPECT_EQ(a.points[i].label, b.points[i].label) << i;
  }
}

// ---------------------------------------------------------------------------------------------
// HTK

TEST(HtkLabel, ParsesTimesScoresAuxiliaryLevelsAndAlternatives) {
  const std::string text =
      "0 2500000 sil -12.5\n"
      "2500000 3100000 h -3.25 hello\n"
      "\n"
      "3100000 4000000 \"two words\" \n"
      "4000000 5000000 'it\\'s'\n"
      "///\n"
      "0 5000000 alternative\n";
  const Annotation annotation = io::ParseHtkLabel(text, "a.lab", "phones");
  ASSERT_EQ(annotation.tiers.size(), 1u);
  const LabelTier& tier = annotation.tiers[0];
  EXPECT_EQ(tier.name, "phones");
  ASSERT_EQ(tier.intervals.size(), 4u);
  EXPECT_EQ(tier.intervals[0].end_s, 0.25);
  EXPECT_EQ(tier.intervals[1].label, "h");
  EXPECT_EQ(tier.intervals[1].start_s, 0.25);
  EXPECT_EQ(tier.intervals[1].end_s, 0.31);
  EXPECT_EQ(tier.intervals[2].label, "two words");
  EXPECT_EQ(tier.intervals[3].label, "it's");
  EXPECT_EQ(annotation.start_s, 0.0);
  EXPECT_EQ(annotation.end_s, 0.5);
  EXPECT_EQ(io::ParseHtkLabel(text, "a.lab", "words").tiers[0].name, "words");
}

TEST(HtkLabel, ReadsTheFirstFileOfAMasterLabelFile) {
  const std::string text = "#!MLF!#\n\"*/a.lab\"\n0 100 x\n100 200 y\n.\n\"*/b.lab\"\n0 100 z\n.\n";
  const Annotation annotation = io::ParseHtkLabel(text, "all.mlf");
  ASSERT_EQ(annotation.tiers[0].intervals.size(), 2u);
  EXPECT_EQ(annotation.tiers[0].intervals[1].label, "y");
  EXPECT_TRUE(io::SniffHtkLabel(Bytes(text)));
}

TEST(HtkLabel, WritesRoundedUnitsAndDropsEmptyIntervals) {
  Annotation annotation;
  annotation.tiers.push_back({"words", TierKind::kInterval, 0, 1, {{0, 0.5, "w"}}, {}});
  annotation.tiers.push_back({"phones", TierKind::kInterval, 0, 1,
                              {{0, 0.12345674, ""}, {0.12345674, 0.5, "a b"}, {0.5, 1.0, "\"q\\"}}, {}});
  EXPECT_EQ(io::SerializeHtkLabel(annotation), "1234567 5000000 \"a b\"\n5000000 10000000 \"\\\"q\\\\\"\n");
  EXPECT_EQ(io::SerializeHtkLabel(annotation, "words"), "0 5000000 w\n");
  EXPECT_THROW(io::SerializeHtkLabel(annotation, "nope"), Error);
  const Annotation back = io::ParseHtkLabel(io::SerializeHtkLabel(annotation), "x");
  ASSERT_EQ(back.tiers[0].intervals.size(), 2u);
  EXPECT_EQ(back.tiers[0].intervals[0].label, "a b");
  EXPECT_EQ(back.tiers[0].intervals[1].label, "\"q\\");
  Annotation points_only;
  points_only.tiers.push_back({"e", TierKind::kPoint, 0, 1, {}, {{0.5, "x"}}});
  EXPECT_THROW(io::SerializeHtkLabel(points_only), Error);
}

TEST(HtkLabel, ErrorsNameTheLine) {
  const auto parse = [](const std::string& text) { return [text] { io::ParseHtkLabel(text, "bad.lab"); }; };
  ExpectFormatError(parse("0 100 a\n100 x b\n"), "bad.lab:2", 2);
  ExpectFormatError(parse("0 100 a\n-5 100 b\n"), "whole numbers >= 0", 2);
  ExpectFormatError(parse("0 100\n"), "a label after", 1);
  ExpectFormatError(parse("justalabel\n"), "start end label", 1);
  ExpectFormatError(parse("0 100 a\n50 150 b\n"), "before the previous interval ends", 2);
  ExpectFormatError(parse("200 100 a\n"), "before it starts", 1);
  ExpectFormatError(parse("0 100 \"open\n"), "closing quote", 1);
  EXPECT_TRUE(io::ParseHtkLabel("", "empty.lab").tiers[0].intervals.empty());
  EXPECT_EQ(io::ParseHtkLabel("0 100 a auxname\n", "aux.lab").tiers[0].intervals[0].label, "a");
}

TEST(HtkLabel, Sniffing) {
  EXPECT_TRUE(io::SniffHtkLabel(Bytes("0 100000 sil\n100000 200000 a -1.5\n")));
  EXPECT_FALSE(io::SniffHtkLabel(Bytes("File type = \"ooTextFile\"\n")));
  EXPECT_FALSE(io::SniffHtkLabel(Bytes("2.1 name 25 100\n")));
  EXPECT_FALSE(io::SniffHtkLabel(Bytes("SAM: 16000\n")));
}

// ---------------------------------------------------------------------------------------------
// JSON

TEST(LabelJson, ReadsThePraatioLayout) {
  const std::string text = R"({"xmin": 0, "xmax": 2.5, "tiers": [
      {"class": "IntervalTier", "name": "words", "xmin": 0, "xmax": 2.5,
       "entries": [[0.1, 0.75, "hello"], [0.75, 1.2, "w\u00f8rld"]]},
      {"class": "TextTier", "name": "tones", "xmin": 0, "xmax": 2.5, "entries": [[0.5, "H*"]]}]})";
  const Annotation annotation = io::ParseLabelJson(text, "a.json");
  EXPECT_EQ(annotation.end_s, 2.5);
  ASSERT_EQ(annotation.tiers.size(), 2u);
  EXPECT_EQ(annotation.tiers[0].intervals[1].label, "w\xC3\xB8rld");
  EXPECT_EQ(annotation.tiers[0].intervals[0].start_s, 0.1);
  EXPECT_EQ(annotation.tiers[1].kind, TierKind::kPoint);
  EXPECT_EQ(annotation.tiers[1].points[0].label, "H*");
  EXPECT_TRUE(io::SniffLabelJson(Bytes(text)));
  EXPECT_FALSE(io::SniffLabelJson(Bytes(R"({"take": 1, "markers": []})")));
}

TEST(LabelJson, ReadsMfasObjectLayoutInFileOrder) {
  const std::string text = "\xEF\xBB\xBF" R"({"start": 0, "end": 1.5, "tiers": {
      "words": {"type": "interval", "entries": [[0.0, 0.6, "hej"], [0.6, 1.5, "d\u00e5"]]},
      "phones": {"type": "interval", "entries": [[0.0, 0.2, "h"], [0.2, 0.6, "\u025b"], [0.6, 1.0, "d"], [1.0, 1.5, "o\u02d0"]]}}})";
  const Annotation annotation = io::ParseLabelJson(text, "mfa.json");
  ASSERT_EQ(annotation.tiers.size(), 2u);
  EXPECT_EQ(annotation.tiers[0].name, "words");  // not sorted alphabetically
  EXPECT_EQ(annotation.tiers[1].name, "phones");
  ASSERT_EQ(annotation.tiers[1].intervals.size(), 4u);
  EXPECT_EQ(annotation.tiers[1].intervals[1].label, "\xC9\x9B");
  EXPECT_EQ(annotation.tiers[1].intervals[3].end_s, 1.5);
  EXPECT_EQ(annotation.tiers[1].end_s, 1.5);
}

TEST(LabelJson, WriteThenReadIsExact) {
  auto rng = test::Rng(11);
  for (int round = 0; round < 30; ++round) {
    const Annotation annotation = RandomAnnotation(rng);
    const Annotation back = io::ParseLabelJson(io::SerializeLabelJson(annotation), "round.json");
    EXPECT_EQ(back.end_s, annotation.end_s);
    ASSERT_EQ(back.tiers.size(), annotation.tiers.size());
    for (std::size_t t = 0; t < back.tiers.size(); ++t) ExpectSameTier(annotation.tiers[t], back.tiers[t]);
  }
}

TEST(LabelJson, ErrorsCarryTheByteOffsetOrThePath) {
  const auto parse = [](const std::string& text) { return [text] { io::ParseLabelJson(text, "bad.json"); }; };
  ExpectFormatError(parse(R"({"xmin": 0, "xmax": 1, "tiers": [)"), "valid JSON", std::nullopt, 33u);
  ExpectFormatError(parse(R"({"xmin": 0, "xmax": 1 "tiers": []})"), "bad.json at byte 28", std::nullopt, 28u);  // the last byte of "tiers"
  ExpectFormatError(parse(R"([1, 2])"), "\"tiers\"");
  ExpectFormatError(parse(R"({"xmin": 0, "tiers": []})"), "missing the number \"xmax\"");
  const std::string head = R"({"xmin": 0, "xmax": 1, "tiers": [{"class": "IntervalTier", "name": "a", "entries": []}, )";
  ExpectFormatError(parse(head + R"({"class": "IntervalTier", "name": "b", "entries": [[0, 0.5, "x"], [0.5, "y"]]}]})"),
                    "tiers[1].entries[1]: expected [start, end, label]");
  ExpectFormatError(parse(head + R"({"class": "IntervalTier", "name": "b", "entries": [[0, 0.5, 3]]}]})"),
                    "tiers[1].entries[0][2]: expected a string, found number");
  ExpectFormatError(parse(head + R"({"class": "IntervalTier", "name": "b", "entries": [[0, 0.5, "x"], [0.4, 1, "y"]]}]})"),
                    "tiers[1].entries[1]: the interval starts at 0.4");
  ExpectFormatError(parse(head + R"({"class": "Tier", "name": "b", "entries": []}]})"), "tiers[1].class");
  ExpectFormatError(parse(R"({"xmin": 0, "xmax": 1e999, "tiers": []})"), "finite");
  ExpectFormatError(parse(R"({"start": 0, "end": 1, "tiers": {"w": {"type": "interval", "entries": {}}}})"),
                    "tiers.w.entries: expected an array");
  ExpectFormatError(parse("{\"xmin\": 0, \"xmax\": 1, \"tiers\": [{\"class\": \"TextTier\", \"name\": \"\xFF\"}]}"),
                    "valid JSON");
}

// ---------------------------------------------------------------------------------------------
// BAS Partitur

const char* const kPartitur =
    "LHD: Partitur 1.3\n"
    "REP: Munich\n"
    "SAM: 16000\n"
    "LBD:\n"
    "ORT: 0 hej\n"
    "ORT: 1 d\xC3\xA5\n"
    "KAN: 0 hEj\n"
    "MAU: 0 3199 -1 <p:>\n"
    "MAU: 3200 799 0 h\n"
    "MAU: 4000 1599 0 E\n"
    "MAU: 5600 799 0 j\n"
    "MAU: 6400 1599 1 d\n"
    "MAU: 8000 3999 1 o:\n"
    "MAU: 12000 3999 -1 <p:>\n"
    "TRN: 3200 8799 0,1 hej d\xC3\xA5\n";

TEST(BasPartitur, InclusiveDurationsAndWordsFromOrt) {
  const Annotation annotation = io::ParseBasPartitur(kPartitur, "a.par");
  ASSERT_EQ(annotation.tiers.size(), 2u);
  const LabelTier& phones = annotation.tiers[0];
  EXPECT_EQ(phones.name, "phones");
  ASSERT_EQ(phones.intervals.size(), 7u);
  EXPECT_EQ(phones.intervals[0].label, "");  // <p:> with word -1 is silence
  EXPECT_EQ(phones.intervals[0].end_s, 0.2);  // (0 + 3199 + 1) / 16000
  EXPECT_EQ(phones.intervals[1].start_s, 0.2);
  EXPECT_EQ(phones.intervals[1].end_s, 0.25);
  EXPECT_EQ(phones.intervals[5].label, "o:");
  EXPECT_EQ(phones.intervals[6].end_s, 1.0);
  const LabelTier& words = annotation.tiers[1];
  EXPECT_EQ(words.name, "words");
  ASSERT_EQ(words.intervals.size(), 2u);
  EXPECT_EQ(words.intervals[0].label, "hej");
  EXPECT_EQ(words.intervals[0].start_s, 0.2);
  EXPECT_EQ(words.intervals[0].end_s, 0.4);
  EXPECT_EQ(words.intervals[1].label, "d\xC3\xA5");
  EXPECT_EQ(words.intervals[1].end_s, 0.75);
  EXPECT_EQ(annotation.end_s, 1.0);
  EXPECT_TRUE(io::SniffBasPartitur(Bytes(kPartitur)));
  EXPECT_FALSE(io::SniffBasPartitur(Bytes("0 100 sil\n")));
}

TEST(BasPartitur, WriteThenReadKeepsPhonesAndWords) {
  const Annotation annotation = io::ParseBasPartitur(kPartitur, "a.par");
  const std::string written = io::SerializeBasPartitur(annotation, 16000);
  EXPECT_TRUE(written.starts_with("LHD: Partitur 1.3\nSAM: 16000\n")) << written;
  EXPECT_NE(written.find("ORT: 1 d\xC3\xA5\nMAU: 0 3199 -1 <p:>\nMAU: 3200 799 0 h\n"), std::string::npos) << written;
  const Annotation back = io::ParseBasPartitur(written, "b.par");
  ASSERT_EQ(back.tiers.size(), 2u);
  ExpectSameTier(annotation.tiers[0], back.tiers[0]);
  ExpectSameTier(annotation.tiers[1], back.tiers[1]);
}

TEST(BasPartitur, RandomRoundTripsQuantiseToSamples) {
  auto rng = test::Rng(13);
  for (int round = 0; round < 20; ++round) {
    Annotation annotation = RandomAnnotation(rng);
    annotation.tiers.resize(2);  // words and phones
    const Annotation back = io::ParseBasPartitur(io::SerializeBasPartitur(annotation, 16000), "r.par");
    const LabelTier& phones = back.tiers[0];
    ASSERT_EQ(phones.intervals.size(), annotation.tiers[1].intervals.size());
    for (std::size_t i = 0; i < phones.intervals.size(); ++i) {
      EXPECT_NEAR(phones.intervals[i].start_s, annotation.tiers[1].intervals[i].start_s, 0.5 / 16000);
      EXPECT_NEAR(phones.intervals[i].end_s, annotation.tiers[1].intervals[i].end_s, 0.5 / 16000);
      EXPECT_EQ(phones.intervals[i].label, annotation.tiers[1].intervals[i].label);
    }
  }
}

TEST(BasPartitur, Errors) {
  const auto parse = [](const std::string& text) { return [text] { io::ParseBasPartitur(text, "bad.par"); }; };
  ExpectFormatError(parse("LHD: Partitur 1.3\nMAU: 0 10 -1 <p:>\n"), "SAM", 1);
  ExpectFormatError(parse("SAM: 0\n"), "positive sample rate", 1);
  ExpectFormatError(parse("SAM: 16000\nMAU: 0 ten -1 a\n"), "MAU: <begin sample>", 2);
  ExpectFormatError(parse("SAM: 16000\nMAU: 0 10 -1\n"), "MAU: <begin sample>", 2);
  ExpectFormatError(parse("SAM: 16000\nORT: 0 a\nMAU: 0 10 4 a\n"), "word number that has an ORT line", 3);
  ExpectFormatError(parse("SAM: 16000\nMAU: 100 10 -1 a\nMAU: 50 10 -1 b\n"), "before the previous interval", 3);
  ExpectFormatError(parse("SAM: 16000\nnot a key line\n"), "KEY: value", 2);
}

// ---------------------------------------------------------------------------------------------
// Text encodings (shared by the TextGrid, HTK and BAS readers)

// A long-style TextGrid with IPA, an escaped quote and a label spanning two lines.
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

std::string WithLineEnds(const std::string& text, const std::string& end) {
  std::string out;
  for (char c : text) {
    if (c == '\n') out += end;
    else out.push_back(c);
  }
  return out;
}

TEST(TextEncoding, AllEncodingsAndLineEndsGiveTheSameGrid) {
  const std::string utf8 = SampleText();
  const Annotation expected = io::ParseTextGrid(utf8, "utf8");
  ASSERT_EQ(expected.tiers[0].intervals[1].label, "\xC9\x95\xC3\xB8 \"x\"");
  ASSERT_EQ(expected.tiers[0].intervals[2].label, "two\nlines");
  ASSERT_EQ(expected.tiers[1].points[0].label, "\xCA\x82");
  const std::vector<std::pair<std::string, std::string>> variants = {
      {"utf8 bom", "\xEF\xBB\xBF" + utf8},
      {"utf16 be bom", io::EncodeUtf16Be(utf8, true)},
      {"utf16 le bom", io::EncodeUtf16Le(utf8, true)},
      {"utf16 be no bom", io::EncodeUtf16Be(utf8, false)},
      {"utf16 le no bom", io::EncodeUtf16Le(utf8, false)},
      {"crlf", WithLineEnds(utf8, "\r\n")},
      {"cr", WithLineEnds(utf8, "\r")},
      {"crlf utf16 le", io::EncodeUtf16Le(WithLineEnds(utf8, "\r\n"), true)},
  };
  for (const auto& [name, bytes] : variants) {
    SCOPED_TRACE(name);
    const Annotation decoded = io::ParseTextGrid(bytes, name);
    ASSERT_EQ(decoded.tiers.size(), expected.tiers.size());
    for (std::size_t t = 0; t < expected.tiers.size(); ++t) ExpectSameTier(expected.tiers[t], decoded.tiers[t]);
  }
}

TEST(TextEncoding, BadUtf16IsAFormatErrorAtItsByte) {
  std::string bytes = io::EncodeUtf16Be(SampleText(), true);
  bytes.insert(10, std::string("\xD8\x00", 2));  // a high surrogate followed by an ASCII unit
  try {
    io::ParseTextGrid(bytes, "bad16.TextGrid");
    FAIL() << "no error";
  } catch (const FormatError& error) {
    EXPECT_EQ(error.position().byte_offset, 10u);
    EXPECT_NE(std::string(error.what()).find("bad16.TextGrid"), std::string::npos);
  }
  EXPECT_THROW(io::ParseTextGrid(io::EncodeUtf16Le(SampleText(), true) + "x", "odd"), FormatError);
  EXPECT_THROW(io::ParseTextGrid(std::string("\xFF\xFE\x00\xDC", 4), "low"), FormatError);
}

TEST(TextEncoding, InvalidUtf8IsReadAsLatin1LikePraat) {
  std::string text = SampleText();
  const std::size_t at = text.find("\xCA\x82");
  text.replace(at, 2, "\xF8");  // ø in ISO 8859-1
  text.replace(text.find("\xC9\x95\xC3\xB8"), 4, "e");
  EXPECT_EQ(io::ParseTextGrid(text, "latin1").tiers[1].points[0].label, "\xC3\xB8");
}

TEST(TextEncoding, LineFormatsAcceptUtf16AndBoms) {
  const std::string htk = "0 100 \xC9\x95\n100 200 b\n";
  for (const std::string& bytes : {io::EncodeUtf16Le(htk, true), io::EncodeUtf16Be(htk, true), "\xEF\xBB\xBF" + htk})
    EXPECT_EQ(io::ParseHtkLabel(bytes, "x.lab").tiers[0].intervals[0].label, "\xC9\x95");
  const std::string bas = "SAM: 100\r\nMAU: 0 9 -1 \xC3\xB8\r\n";
  EXPECT_EQ(io::ParseBasPartitur(io::EncodeUtf16Be(bas, true), "x.par").tiers[0].intervals[0].label, "\xC3\xB8");
  EXPECT_THROW(io::EncodeUtf16Be("\xFF", true), Error);
}

// ---------------------------------------------------------------------------------------------
// Across formats: what each target can hold survives.

TEST(LabelFormats, RoundTripsTextGridLongShortJsonHtk) {
  auto rng = test::Rng(17);
  for (int round = 0; round < 25; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const Annotation original = RandomAnnotation(rng);
    const Annotation from_long = io::ParseTextGrid(io::SerializeTextGrid(original, io::TextGridStyle::kLong), "a");
    const Annotation from_short = io::ParseTextGrid(io::SerializeTextGrid(from_long, io::TextGridStyle::kShort), "b");
    const Annotation from_json = io::ParseLabelJson(io::SerializeLabelJson(from_short), "c");
    ASSERT_EQ(from_json.tiers.size(), original.tiers.size());
    for (std::size_t t = 0; t < original.tiers.size(); ++t) ExpectSameTier(original.tiers[t], from_json.tiers[t]);
    // HTK holds one tier, in 100 ns units, without the empty intervals.
    const Annotation from_htk = io::ParseHtkLabel(io::SerializeHtkLabel(from_json), "d", "phones");
    std::vector<Interval> expected;
    for (const Interval& interval : original.tiers[1].intervals)
      if (!interval.label.empty()) expected.push_back(interval);
    ASSERT_EQ(from_htk.tiers.size(), 1u);
    ASSERT_EQ(from_htk.tiers[0].intervals.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_NEAR(from_htk.tiers[0].intervals[i].start_s, expected[i].start_s, 0.5e-7 + 1e-15);
      EXPECT_NEAR(from_htk.tiers[0].intervals[i].end_s, expected[i].end_s, 0.5e-7 + 1e-15);
      EXPECT_EQ(from_htk.tiers[0].intervals[i].label, expected[i].label);
    }
    // And back into a TextGrid, where the dropped stretches return as empty intervals.
    const Annotation again = io::ParseTextGrid(io::SerializeTextGrid(from_htk, io::TextGridStyle::kChronological), "e");
    for (const Interval& interval : again.tiers[0].intervals)
      if (!interval.label.empty()) {
        EXPECT_NE(std::find_if(expected.begin(), expected.end(),
                               [&](const Interval& e) {
                                 return e.label == interval.label && std::fabs(e.start_s - interval.start_s) < 1e-7;
                               }),
                  expected.end());
      }
  }
}

}  // namespace
}  // namespace facecap

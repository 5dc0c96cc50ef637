#include "core/speech/viseme_map.h"

#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/speech/prompts.h"
#include "tests/test_support.h"

namespace facecap::core {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

class VisemeMapTest : public ::testing::Test {
 protected:
  std::string ClassOf(PhoneSet set, const std::string& phone) const {
    const auto index = map_.Lookup(set, phone);
    return index ? map_.class_name(*index) : "<none>";
  }
  int Class(const std::string& name) const {
    const auto index = map_.FindClass(name);
    EXPECT_TRUE(index) << name;
    return index.value_or(-1);
  }
  VisemeMap map_ = VisemeMap::Default();
};

TEST_F(VisemeMapTest, TwentyFiveSwedishClasses) {
  ASSERT_EQ(map_.class_count(), 25);
  std::vector<std::string> names;
  for (int i = 0; i < map_.class_count(); ++i) names.push_back(map_.class_name(i));
  EXPECT_THAT(names, ElementsAre("sil", "PBM", "FV", "TDN", "S", "L", "R", "RETRO", "SJ", "TJ", "J", "KGN", "H",
                                 "II", "IE", "EE", "YY", "UH", "OE", "UU", "OU", "AO", "AA", "A", "SCHWA"));
  EXPECT_EQ(map_.class_name(map_.silence_class()), "sil");
}

TEST_F(VisemeMapTest, EspeakMnemonics) {
  const auto set = PhoneSet::kEspeakSwedish;
  EXPECT_EQ(ClassOf(set, "sx"), "SJ");
  EXPECT_EQ(ClassOf(set, "S;"), "TJ");
  EXPECT_EQ(ClassOf(set, "rd"), "RETRO");
  EXPECT_EQ(ClassOf(set, "s."), "RETRO");
  EXPECT_EQ(ClassOf(set, "R"), "R");
  EXPECT_EQ(ClassOf(set, "u-"), "UH");
  EXPECT_EQ(ClassOf(set, "8"), "OE");
  EXPECT_EQ(ClassOf(set, "Y:"), "OE");
  EXPECT_EQ(ClassOf(set, "W"), "OE");
  EXPECT_EQ(ClassOf(set, "y:"), "YY");
  EXPECT_EQ(ClassOf(set, "E-"), "SCHWA");
  EXPECT_EQ(ClassOf(set, "A:"), "AA");
  EXPECT_EQ(ClassOf(set, "a"), "A");
  EXPECT_EQ(ClassOf(set, "N"), "KGN");
  EXPECT_EQ(ClassOf(set, ";"), "J");
  for (const char* pause : {"_", "_:", "_!"}) EXPECT_EQ(map_.Lookup(set, pause), map_.silence_class());
  // Normalisation: stress marks of `espeak-ng -x`, geminates of the -x output (k:).
  EXPECT_EQ(ClassOf(set, "'A:"), "AA");
  EXPECT_EQ(ClassOf(set, ",a"), "A");
  EXPECT_EQ(ClassOf(set, "k:"), "KGN");
  EXPECT_EQ(ClassOf(set, "n:"), "TDN");
  EXPECT_EQ(ClassOf(set, "Q"), "<none>");
}

TEST_F(VisemeMapTest, SwedishSampa) {
  const auto set = PhoneSet::kSampaSwedish;
  for (const char* retroflex : {"rt", "rd", "rn", "rs", "rl"}) EXPECT_EQ(ClassOf(set, retroflex), "RETRO");
  EXPECT_EQ(ClassOf(set, "S"), "SJ");
  EXPECT_EQ(ClassOf(set, "C"), "TJ");
  EXPECT_EQ(ClassOf(set, "{:"), "EE");
  EXPECT_EQ(ClassOf(set, "9:"), "OE");
  EXPECT_EQ(ClassOf(set, "}:"), "UH");
  EXPECT_EQ(ClassOf(set, "u0"), "OE");
  EXPECT_EQ(ClassOf(set, "i:"), "II");
  EXPECT_EQ(ClassOf(set, "I"), "IE");
  EXPECT_EQ(ClassOf(set, "e:"), "IE");
  EXPECT_EQ(ClassOf(set, "@"), "SCHWA");
  EXPECT_EQ(ClassOf(set, "<p:>"), "sil");
  EXPECT_EQ(ClassOf(set, "\"A:"), "AA");  // SAMPA primary stress
}

TEST_F(VisemeMapTest, Ipa) {
  const auto set = PhoneSet::kIpa;
  EXPECT_EQ(ClassOf(set, "ɧ"), "SJ");
  EXPECT_EQ(ClassOf(set, "ɕ"), "TJ");
  for (const char* retroflex : {"ʈ", "ɖ", "ɳ", "ʂ", "ɭ"}) EXPECT_EQ(ClassOf(set, retroflex), "RETRO");
  EXPECT_EQ(ClassOf(set, "ʉː"), "UH");
  EXPECT_EQ(ClassOf(set, "øː"), "OE");
  EXPECT_EQ(ClassOf(set, "œ"), "OE");
  EXPECT_EQ(ClassOf(set, "ɵ"), "OE");
  EXPECT_EQ(ClassOf(set, "ɛː"), "EE");
  EXPECT_EQ(ClassOf(set, "ɑː"), "AA");
  EXPECT_EQ(ClassOf(set, "ɔ"), "AO");
  EXPECT_EQ(ClassOf(set, "ʊ"), "OU");
  EXPECT_EQ(ClassOf(set, "ʏ"), "YY");
  EXPECT_EQ(ClassOf(set, "ŋ"), "KGN");
  EXPECT_EQ(ClassOf(set, "ˈɑː"), "AA");  // stress stripped
  EXPECT_EQ(ClassOf(set, "kː"), "KGN");  // length fallback
}

TEST_F(VisemeMapTest, ArpabetMapsToNearestClass) {
  const auto set = PhoneSet::kArpabet;
  EXPECT_EQ(ClassOf(set, "P"), "PBM");
  EXPECT_EQ(ClassOf(set, "SH"), "SJ");
  EXPECT_EQ(ClassOf(set, "CH"), "TJ");
  EXPECT_EQ(ClassOf(set, "NG"), "KGN");
  EXPECT_EQ(ClassOf(set, "IY1"), "II");  // stress digit stripped
  EXPECT_EQ(ClassOf(set, "aa0"), "AA");  // case-insensitive
  EXPECT_EQ(ClassOf(set, "AX"), "SCHWA");
  EXPECT_EQ(ClassOf(set, "sil"), "sil");
  EXPECT_EQ(ClassOf(set, "XX"), "<none>");
}

TEST_F(VisemeMapTest, UnknownPhonesAreListedOnce) {
  EXPECT_THAT(map_.UnknownPhones(PhoneSet::kSampaSwedish, {"p", "Q", "a", "Q", "x-y", "rt"}),
              ElementsAre("Q", "x-y"));
  EXPECT_TRUE(map_.UnknownPhones(PhoneSet::kEspeakSwedish, {"h", "E", "j", "_"}).empty());
}

TEST_F(VisemeMapTest, Mpeg4AndAvatarVisemes) {
  EXPECT_EQ(map_.ToMpeg4Viseme(Class("sil")), 0);
  EXPECT_EQ(map_.ToMpeg4Viseme(Class("PBM")), 1);
  EXPECT_EQ(map_.ToMpeg4Viseme(Class("FV")), 2);
  EXPECT_EQ(map_.ToMpeg4Viseme(Class("SJ")), 6);
  EXPECT_EQ(map_.ToMpeg4Viseme(Class("S")), 7);
  EXPECT_EQ(map_.ToMpeg4Viseme(Class("AA")), 10);
  EXPECT_EQ(map_.ToMpeg4Viseme(Class("UU")), 14);
  EXPECT_EQ(map_.ToMpeg4Viseme(99), std::nullopt);
  EXPECT_EQ(map_.ToAvatarViseme(Class("sil")), "sil");
  EXPECT_EQ(map_.ToAvatarViseme(Class("PBM")), "PP");
  EXPECT_EQ(map_.ToAvatarViseme(Class("TJ")), "CH");
  EXPECT_EQ(map_.ToAvatarViseme(Class("KGN")), "kk");
  EXPECT_EQ(map_.ToAvatarViseme(Class("R")), "RR");
  EXPECT_EQ(map_.ToAvatarViseme(Class("OE")), "O");
  EXPECT_EQ(map_.ToAvatarViseme(Class("II")), "I");
  // Every class has an MPEG-4 viseme in range.
  for (int i = 0; i < map_.class_count(); ++i) {
    const auto viseme = map_.ToMpeg4Viseme(i);
    ASSERT_TRUE(viseme) << map_.class_name(i);
    EXPECT_GE(*viseme, 0);
    EXPECT_LE(*viseme, 14);
  }
}

TEST(PhoneSetTest, ParseAndToStringRoundTrip) {
  for (const PhoneSet set : kAllPhoneSets) EXPECT_EQ(ParsePhoneSet(ToString(set)), set);
  EXPECT_EQ(ParsePhoneSet("IPA"), PhoneSet::kIpa);
  EXPECT_EQ(ParsePhoneSet("sampa"), std::nullopt);
}

// A minimal valid file, with `replace` applied to break it.
std::string MiniMap(const std::string& espeak_map) {
  return R"({"format": "facecap-viseme-map", "version": 1, "silence_class": "sil",
  "classes": [{"name": "sil", "mpeg4": 0, "avatar": "sil"}, {"name": "PBM", "mpeg4": 1, "avatar": "PP"}],
  "phone_sets": {"espeak-sv": {"map": )" +
         espeak_map + R"(},
    "sampa-sv": {"map": []}, "ipa": {"map": []}, "arpabet": {"map": []}}})";
}

std::string LoadError(const test::TempDir& dir, const std::string& text) {
  const auto path = dir / "bad.json";
  test::WriteText(path, text);
  try {
    VisemeMap::Load(path);
  } catch (const FormatError& error) {
    EXPECT_EQ(error.path(), path.string());
    return error.what();
  }
  ADD_FAILURE() << "no FormatError for " << text;
  return {};
}

TEST(VisemeMapLoadTest, ValidatesAndNamesFileAndEntry) {
  test::TempDir dir;
  const auto good = dir / "good.json";
  test::WriteText(good, MiniMap(R"([{"class": "PBM", "phones": ["p", "b"]}, {"class": "sil", "phones": ["_"]}])"));
  const VisemeMap map = VisemeMap::Load(good);
  EXPECT_EQ(map.class_count(), 2);
  EXPECT_EQ(map.Lookup(PhoneSet::kEspeakSwedish, "b"), 1);
  EXPECT_EQ(map.Lookup(PhoneSet::kSampaSwedish, "b"), std::nullopt);

  const std::string file = (dir / "bad.json").string();
  std::string message = LoadError(dir, MiniMap(R"([{"class": "PBM", "phones": ["p"]}, {"class": "XYZ", "phones": ["m"]}])"));
  EXPECT_THAT(message, HasSubstr(file));
  EXPECT_THAT(message, HasSubstr("phone_sets.espeak-sv.map[1]"));
  EXPECT_THAT(message, HasSubstr("\"XYZ\""));

  message = LoadError(dir, MiniMap(R"([{"class": "PBM", "phones": ["p", "b"]}, {"class": "sil", "phones": ["p"]}])"));
  EXPECT_THAT(message, HasSubstr("phone_sets.espeak-sv.map[1]"));
  EXPECT_THAT(message, HasSubstr("phone \"p\" is already mapped"));

  std::string text = MiniMap("[]");
  text.replace(text.find("\"PBM\""), 5, "\"sil\"");
  EXPECT_THAT(LoadError(dir, text), HasSubstr("classes[1]: class name \"sil\" is used twice"));

  text = MiniMap("[]");
  text.replace(text.find("\"PP\""), 4, "\"XX\"");
  EXPECT_THAT(LoadError(dir, text), HasSubstr("classes[1].avatar"));

  text = MiniMap("[]");
  text.replace(text.find("\"ipa\": {\"map\": []}, "), 20, "");
  EXPECT_THAT(LoadError(dir, text), HasSubstr("missing \"ipa\""));

  message = LoadError(dir, MiniMap("[").substr(0, 80));
  EXPECT_THAT(message, HasSubstr("valid JSON"));
  EXPECT_THAT(message, HasSubstr(file));

  // A number a double cannot hold is a format error too, not a library exception.
  message = LoadError(dir, "{\"format\": 1e999}");
  EXPECT_THAT(message, HasSubstr("numbers a double can hold"));
  EXPECT_THROW(VisemeMap::Load(dir / "absent.json"), IoError);
}

TEST(PromptsTest, DefaultPromptsAreSwedishSentences) {
  const std::vector<Prompt> prompts = DefaultPrompts();
  ASSERT_GE(prompts.size(), 75u);
  std::set<std::string> ids;
  bool has_a_ring = false, has_a_umlaut = false, has_o_umlaut = false;
  for (const Prompt& prompt : prompts) {
    EXPECT_TRUE(ids.insert(prompt.id).second) << prompt.id;
    ASSERT_FALSE(prompt.text.empty()) << prompt.id;
    int words = 1;
    for (const char c : prompt.text) words += c == ' ';
    EXPECT_GE(words, 5) << prompt.id;
    EXPECT_LE(words, 12) << prompt.id;
    EXPECT_EQ(prompt.text.back(), '.') << prompt.id;
    has_a_ring |= prompt.text.find("å") != std::string::npos;
    has_a_umlaut |= prompt.text.find("ä") != std::string::npos;
    has_o_umlaut |= prompt.text.find("ö") != std::string::npos;
  }
  EXPECT_EQ(prompts.front().id, "s001");
  EXPECT_TRUE(ids.count("s075"));
  EXPECT_TRUE(has_a_ring && has_a_umlaut && has_o_umlaut);
}

TEST(PromptsTest, BadFilesNameTheLine) {
  test::TempDir dir;
  const auto path = dir / "prompts.tsv";
  const auto line_of = [&](const std::string& text) -> std::optional<std::uint64_t> {
    test::WriteText(path, text);
    try {
      LoadPrompts(path);
    } catch (const FormatError& error) {
      EXPECT_EQ(error.path(), path.string());
      return error.position().line;
    }
    return std::nullopt;
  };
  EXPECT_EQ(line_of("# header\na1\tEtt.\na2 no tab here\n"), 3u);
  EXPECT_EQ(line_of("a1\tEtt.\n\na1\tTvå.\n"), 3u);
  EXPECT_EQ(line_of("a1\t   \n"), 1u);
  EXPECT_EQ(line_of("\tEtt.\n"), 1u);
  EXPECT_EQ(line_of("a1\tbad \xC3( utf8\n"), 1u);

  test::WriteText(path, "a1\tEtt.\na1\tTvå.\n");
  try {
    LoadPrompts(path);
    FAIL();
  } catch (const FormatError& error) {
    EXPECT_THAT(error.what(), HasSubstr("duplicate prompt id \"a1\" (first used on line 1)"));
  }

  test::WriteText(path, "\xEF\xBB\xBF# header\r\nb1\tHej på dig.\r\n\r\nb2\tGod natt.\r\n");
  const auto prompts = LoadPrompts(path);
  ASSERT_EQ(prompts.size(), 2u);
  EXPECT_EQ(prompts[0].id, "b1");
  EXPECT_EQ(prompts[0].text, "Hej på dig.");
  EXPECT_EQ(prompts[1].text, "God natt.");
  EXPECT_THROW(LoadPrompts(dir / "absent.tsv"), IoError);
}

}  // namespace
}  // namespace facecap::core

// Label edits as data (issue 19, "Labels"): every kind applied and taken back exactly, JSON and
// crash-journal round trips, stale edits refused with the tier and interval named; a UTF-16
// short-form CRLF TextGrid given a point tier staying UTF-16 short form CRLF, which Praat reads.
// The studio's label editing is viewer_labels_test.cpp.
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid.h"
#include "tests/test_support.h"
#include "tests/viewer/label_test_support.h"
#include "viewer/edit_journal.h"
#include "viewer/label_document.h"
#include "viewer/label_history.h"
#include "viewer/studio_options.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Annotation;
using core::LabelTier;
using core::TierKind;
using namespace facecap::viewer;
using Kind = LabelEdit::Kind;

// ---------------------------------------------------------------------------------------------
// Edits as data.

Annotation Grid() {
  Annotation grid;
  grid.start_s = 0.0;
  grid.end_s = 3.0;
  grid.tiers.push_back({"words", TierKind::kInterval, 0.0, 3.0, {{0.0, 1.0, "a"}, {1.0, 2.0, "b"}, {2.0, 3.0, ""}}, {}});
  grid.tiers.push_back({"events", TierKind::kPoint, 0.0, 3.0, {}, {{0.5, "x"}, {1.5, "y"}}});
  return grid;
}

LabelEdit Make(Kind kind, const std::string& tier, int index) {
  LabelEdit edit;
  edit.kind = kind;
  edit.tier = tier;
  edit.index = index;
  return edit;
}

// One edit of every kind over Grid(), each with what the grid must hold after it.
struct Case {
  LabelEdit edit;
  std::function<void(const Annotation&)> check;
};
std::vector<Case> EveryKind() {
  std::vector<Case> cases;
  LabelEdit e = Make(Kind::kBoundary, "words", 0);
  e.old_s = 1.0, e.new_s = 1.25;
  cases.push_back({e, [](const Annotation& a) { EXPECT_EQ(a.tiers[0].intervals[1].start_s, 1.25); }});
  e = Make(Kind::kLabel, "words", 1);
  e.old_label = "b", e.new_label = "bå";
  cases.push_back({e, [](const Annotation& a) { EXPECT_EQ(a.tiers[0].intervals[1].label, "bå"); }});
  e = Make(Kind::kAddBoundary, "words", 1);
  e.new_s = 1.5, e.old_label = "b";
  cases.push_back({e, [](const Annotation& a) {
                     ASSERT_EQ(a.tiers[0].intervals.size(), 4u);
                     EXPECT_EQ(a.tiers[0].intervals[1].end_s, 1.5);
                     EXPECT_EQ(a.tiers[0].intervals[1].label, "b") << "the left keeps the label";
                     EXPECT_EQ(a.tiers[0].intervals[2].start_s, 1.5);
                     EXPECT_EQ(a.tiers[0].intervals[2].end_s, 2.0);
                     EXPECT_EQ(a.tiers[0].intervals[2].label, "");
                   }});
  e = Make(Kind::kRemoveBoundary, "words", 0);
  e.old_s = 1.0, e.old_label = "a", e.right_label = "b", e.new_label = "ab";
  cases.push_back({e, [](const Annotation& a) {
                     ASSERT_EQ(a.tiers[0].intervals.size(), 2u);
                     EXPECT_EQ(a.tiers[0].intervals[0].end_s, 2.0);
                     EXPECT_EQ(a.tiers[0].intervals[0].label, "ab") << "labels joined as Praat joins them";
                   }});
  e = Make(Kind::kInsertTier, "notes", 1);
  e.tier_content = LabelTier{"notes", TierKind::kInterval, 0.0, 3.0, {{0.0, 3.0, ""}}, {}};
  cases.push_back({e, [](const Annotation& a) {
                     ASSERT_EQ(a.tiers.size(), 3u);
                     EXPECT_EQ(a.tiers[1].name, "notes");
                     EXPECT_EQ(a.tiers[2].name, "events");
                   }});
  e = Make(Kind::kRemoveTier, "events", 1);
  e.tier_content = Grid().tiers[1];
  cases.push_back({e, [](const Annotation& a) {
                     ASSERT_EQ(a.tiers.size(), 1u);
                     EXPECT_EQ(a.tiers[0].name, "words");
                   }});
  e = Make(Kind::kRenameTier, "words", 0);
  e.new_name = "orth";
  cases.push_back({e, [](const Annotation& a) {
                     EXPECT_EQ(a.tiers[0].name, "orth");
                     EXPECT_EQ(a.FindTier("words"), nullptr);
                   }});
  e = Make(Kind::kAddPoint, "events", 1);
  e.new_s = 1.0, e.new_label = "m";
  cases.push_back({e, [](const Annotation& a) {
                     ASSERT_EQ(a.tiers[1].points.size(), 3u);
                     EXPECT_EQ(a.tiers[1].points[1].time_s, 1.0);
                     EXPECT_EQ(a.tiers[1].points[1].label, "m");
                   }});
  e = Make(Kind::kRemovePoint, "events", 0);
  e.old_s = 0.5, e.old_label = "x";
  cases.push_back({e, [](const Annotation& a) {
                     ASSERT_EQ(a.tiers[1].points.size(), 1u);
                     EXPECT_EQ(a.tiers[1].points[0].label, "y");
                   }});
  e = Make(Kind::kMovePoint, "events", 1);
  e.old_s = 1.5, e.new_s = 2.5;
  cases.push_back({e, [](const Annotation& a) { EXPECT_EQ(a.tiers[1].points[1].time_s, 2.5); }});
  e = Make(Kind::kPointLabel, "events", 0);
  e.old_label = "x", e.new_label = "z";
  cases.push_back({e, [](const Annotation& a) { EXPECT_EQ(a.tiers[1].points[0].label, "z"); }});
  return cases;
}

TEST(LabelEdits, EveryKindAppliesAndIsTakenBackExactly) {
  const std::string before = CanonicalLabels(Grid());
  for (const Case& c : EveryKind()) {
    SCOPED_TRACE(LabelEditToJson(c.edit).dump());
    Annotation grid = Grid();
    ASSERT_TRUE(LabelEditFits(grid, c.edit, true));
    EXPECT_FALSE(LabelEditFits(grid, c.edit, false)) << "not applied yet: it cannot be taken back";
    ApplyLabelEdit(grid, c.edit, true);
    c.check(grid);
    EXPECT_NE(CanonicalLabels(grid), before);
    EXPECT_FALSE(LabelEditFits(grid, c.edit, true)) << "applied once: it does not fit a second time";
    ApplyLabelEdit(grid, c.edit, false);
    EXPECT_EQ(CanonicalLabels(grid), before);
  }
}

TEST(LabelEdits, EveryKindRoundTripsThroughJsonAndTheCrashJournal) {
  const std::vector<Case> cases = EveryKind();
  std::vector<JournalRecord> records;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const LabelEdit& edit = cases[k].edit;
    const nlohmann::json json = LabelEditToJson(edit);
    EXPECT_EQ(LabelEditFromJson(nlohmann::json::parse(json.dump())), edit) << json.dump();
    JournalRecord record;
    record.unix_ms = 1700000000000 + static_cast<std::int64_t>(k);
    record.position = static_cast<std::int64_t>(k);
    record.command.kind = JournalCommand::Kind::kLabelEdit;
    record.command.text = "edit " + std::to_string(k);
    record.command.label = edit;
    records.push_back(record);
  }
  // Times that text would round: JSON keeps them exactly.
  LabelEdit odd = cases[2].edit;
  odd.new_s = 1.2345678901234567;
  EXPECT_EQ(LabelEditFromJson(nlohmann::json::parse(LabelEditToJson(odd).dump())).new_s, odd.new_s);
  TempDir dir;
  const fs::path path = dir / kEditJournalFileName;
  { auto writer = EditJournalWriter::Create(path, "x", {}, records); }
  const EditJournalContents contents = ReadEditJournal(path);
  EXPECT_TRUE(contents.stop_reason.empty()) << contents.stop_reason;
  ASSERT_EQ(contents.records.size(), records.size());
  for (std::size_t k = 0; k < records.size(); ++k) {
    EXPECT_EQ(contents.records[k].command.label, records[k].command.label) << k;
    EXPECT_EQ(contents.records[k].command.text, records[k].command.text);
  }
  EXPECT_THROW(LabelEditFromJson(nlohmann::json{{"op", "split"}, {"tier", "words"}}), Error);
}

std::string Refusal(const Annotation& grid, const LabelEdit& edit, bool forward) {
  Annotation copy = grid;
  try {
    ApplyLabelEdit(copy, edit, forward);
  } catch (const Error& error) {
    EXPECT_EQ(CanonicalLabels(copy), CanonicalLabels(grid)) << "a refused edit changes nothing";
    return error.what();
  }
  return "(applied)";
}

TEST(LabelEdits, AStaleEditIsRefusedNamingTheTierAndTheInterval) {
  Annotation changed = Grid();
  changed.tiers[0].intervals[1].label = "c";  // someone relabelled interval 1 since
  changed.tiers[0].intervals[0].end_s = changed.tiers[0].intervals[1].start_s = 0.9;
  changed.tiers[1].points[1].time_s = 1.6;
  const std::vector<Case> cases = EveryKind();
  EXPECT_EQ(Refusal(changed, cases[2].edit, true),
            "the label edit no longer fits the labels: interval 1 of tier \"words\" is labelled \"c\", not \"b\"");
  EXPECT_EQ(Refusal(changed, cases[3].edit, true),
            "the label edit no longer fits the labels: the boundary after interval 0 of tier \"words\" is at 0.9 s, not 1 s");
  EXPECT_NE(Refusal(changed, cases[9].edit, true).find("point 1 of tier \"events\" is at 1.6 s, not 1.5 s"), std::string::npos);
  // A removed tier that changed since cannot come back as it was, nor be removed as it was.
  Annotation extra = Grid();
  extra.tiers[1].points.push_back({2.9, "w"});
  EXPECT_NE(Refusal(extra, cases[5].edit, true).find("tier \"events\" is no longer what the edit holds (it now has 3 points)"),
            std::string::npos);
  EXPECT_NE(Refusal(Grid(), cases[4].edit, false).find("there is no tier \"notes\""), std::string::npos);
  // Adding a boundary outside its interval.
  LabelEdit outside = cases[2].edit;
  outside.new_s = 2.5;
  EXPECT_NE(Refusal(Grid(), outside, true).find("interval 1 of tier \"words\" runs from 1 s to 2 s: 2.5 s is not inside it"),
            std::string::npos);
}

TEST(LabelFileForm, AUtf16ShortTextGridWithANewPointTierStaysUtf16ShortAndPraatReadsIt) {
  TempDir dir;
  const fs::path file = dir / "utf16.TextGrid";
  // As Praat on Windows might leave it: short form, UTF-16 LE with a BOM, CRLF.
  std::string text = io::SerializeTextGrid(Grid(), io::TextGridStyle::kShort);
  if (text.size() >= 2 && text[0] == '\xFE') text = io::DecodeText(text, "grid");
  std::string crlf;
  for (char c : text) c == '\n' ? crlf += "\r\n" : crlf += c;
  io::WriteFileAtomically(file, io::EncodeUtf16Le(crlf, true));

  Annotation grid = io::ReadAnnotation(file);
  TakeLabels labels(grid, {file, 0.0, 1.0, "test"}, 3.0);
  labels.Apply(labels.PlanInsertTier(2, "tones", TierKind::kPoint), true);
  labels.Apply(labels.PlanAddPoint("tones", 0.75, "H*"), true);
  labels.Apply(labels.PlanAddPoint("tones", 2.25, "L%é"), true);
  labels.Apply(labels.PlanAddBoundary("words", 2.5), true);
  labels.Save();

  const std::string bytes = ReadText(file);
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(bytes.substr(0, 2), std::string("\xFF\xFE")) << "UTF-16 LE with its BOM kept";
  io::TextEncoding encoding{};
  const std::string decoded = io::DecodeText(bytes, file.string(), &encoding);
  EXPECT_EQ(encoding, io::TextEncoding::kUtf16Le);
  EXPECT_EQ(decoded.find("xmin ="), std::string::npos) << "still the short form";
  EXPECT_NE(decoded.find("\r\n"), std::string::npos) << "CRLF kept";
  std::string expected = io::SerializeTextGrid(labels.annotation(), io::TextGridStyle::kShort);
  expected = io::DecodeText(expected, "expected");  // non-ASCII: Praat's own writer gives UTF-16 BE
  std::string expected_crlf;
  for (char c : expected) c == '\n' ? expected_crlf += "\r\n" : expected_crlf += c;
  EXPECT_EQ(decoded, expected_crlf);
  EXPECT_EQ(CanonicalLabels(io::ReadAnnotation(file)), CanonicalLabels(labels.annotation()));

  // A long-form UTF-8 file stays long-form UTF-8 (no BOM) even with a non-ASCII label.
  const fs::path plain = dir / "plain.TextGrid";
  io::WriteTextGrid(Grid(), plain);
  TakeLabels plain_labels(io::ReadAnnotation(plain), {plain, 0.0, 1.0, "test"}, 3.0);
  plain_labels.Apply(plain_labels.PlanLabel("words", 2, "ö"), true);
  plain_labels.Save();
  const std::string plain_bytes = ReadText(plain);
  EXPECT_EQ(plain_bytes.rfind("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0", 0), 0u) << plain_bytes.substr(0, 80);
  EXPECT_TRUE(io::IsValidUtf8(plain_bytes));

  if (!PraatOnPath()) GTEST_SKIP() << "praat is not on PATH (run.sh installs it): the Praat read is skipped";
  std::string report;
  const Annotation seen = PraatReads(file, &report);
  ExpectPraatSees(labels.annotation(), seen, report);
}

TEST(LabelOptions, ViewAndSelectionAreParsedAndBadRangesRefused) {
  int code = -1;
  const auto options = ParseStudioOptions({"facecap-studio", "/s", "--take", "t1", "--view", "0.8:2.5", "--selection", "1.3:1.62"}, &code);
  ASSERT_TRUE(options);
  EXPECT_EQ(options->view, (std::pair{0.8, 2.5}));
  EXPECT_EQ(options->selection, (std::pair{1.3, 1.62}));
  EXPECT_FALSE(ParseStudioOptions({"facecap-studio", "/s", "--take", "t1", "--selection", "2:1"}, &code));
  EXPECT_EQ(code, 2);
  EXPECT_FALSE(ParseStudioOptions({"facecap-studio", "/s", "--take", "t1", "--view", "a:b"}, &code));
  EXPECT_FALSE(ParseStudioOptions({"facecap-studio", "/s", "--view", "0:1"}, &code)) << "needs a take";
}

}  // namespace
}  // namespace facecap::test

// The cleaning panel's relabel, unlabelled-track and trim edits, driven through its widgets (range
// boxes, combo boxes, buttons): values moved and flagged, undo restoring the take exactly, a
// simulated unlabelled take's track assigned, and a trim saved and read back from disk.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <QComboBox>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTest>
#include <QUndoStack>
#include <nlohmann/json.hpp>

#include "acquisition/catalog/catalog.h"
#include "core/io/registry.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid.h"
#include "prep/sync_detect.h"
#include "sim/simulator.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_panel.h"
#include "viewer/error_report.h"
#include "viewer/label_document.h"
#include "viewer/main_window.h"
#include "viewer/studio_context.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

// The panel's widgets by object name, as a user reaches them.
struct PanelWidgets {
  explicit PanelWidgets(CleaningPanel* panel)
      : first(panel->findChild<QSpinBox*>("range_first")),
        last(panel->findChild<QSpinBox*>("range_last")),
        relabel_to(panel->findChild<QComboBox*>("relabel_to")),
        relabel(panel->findChild<QPushButton*>("relabel")),
        tracks(panel->findChild<QComboBox*>("unlabelled_tracks")),
        assign_to(panel->findChild<QComboBox*>("assign_to")),
        assign(panel->findChild<QPushButton*>("assign_track")),
        trim(panel->findChild<QPushButton*>("trim_take")),
        note(panel->findChild<QLabel*>("unlabelled_note")),
        result(panel->findChild<QLabel*>("cleaning_result")) {}
  bool complete() const { return first && last && relabel_to && relabel && tracks && assign_to && assign && trim && note && result; }
  void SetRange(int from, int to) {
    first->setValue(from);
    last->setValue(to);
  }
  static void Choose(QComboBox* box, const QString& text) { box->setCurrentIndex(box->findText(text)); }
  QSpinBox *first, *last;
  QComboBox* relabel_to;
  QPushButton* relabel;
  QComboBox* tracks;
  QComboBox* assign_to;
  QPushButton* assign;
  QPushButton* trim;
  QLabel *note, *result;
};

TEST(StudioCleaning, RelabelsARangeAndUndoRestoresIt) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 1, {Emotion::kNeutral}, 31);
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session, FirstTake(session)));
  window->ShowPanel("cleaning");
  StudioContext* context = window->context();
  PanelWidgets ui(window->cleaning());
  ASSERT_TRUE(ui.complete());
  const core::Take& lab = context->take()->lab;
  const int source = lab.FindMarker("LowerLipMid"), target = lab.FindMarker("UpperLipMid");
  ASSERT_GE(source, 0);
  ASSERT_GE(target, 0);
  const int first = 30, last = 69;

  // The target has samples there: a click is refused (headless: no dialog), nothing changes.
  const core::Take opened = lab;
  context->SelectMarker(source);
  ui.SetRange(first, last);
  PanelWidgets::Choose(ui.relabel_to, "UpperLipMid");
  QTest::mouseClick(ui.relabel, Qt::LeftButton);
  EXPECT_TRUE(ui.result->text().contains("confirm overwriting")) << ui.result->text().toStdString();
  EXPECT_EQ(context->undo_stack()->count(), 0);
  EXPECT_TRUE(SamplesMatch(context->take()->lab, opened));

  // Bad input says what is wrong: the marker itself, an empty range.
  PanelWidgets::Choose(ui.relabel_to, "LowerLipMid");
  QTest::mouseClick(ui.relabel, Qt::LeftButton);
  EXPECT_TRUE(ui.result->text().contains("cannot be relabelled as itself")) << ui.result->text().toStdString();
  ui.SetRange(last, first);
  PanelWidgets::Choose(ui.relabel_to, "UpperLipMid");
  QTest::mouseClick(ui.relabel, Qt::LeftButton);
  EXPECT_TRUE(ui.result->text().contains("before its first")) << ui.result->text().toStdString();
  EXPECT_EQ(context->undo_stack()->count(), 0);
  TakeRecentErrors();

  // Empty the target's range first (Delete), then relabel into it.
  context->SelectMarker(target);
  ui.SetRange(first, last);
  ASSERT_TRUE(window->cleaning()->Delete());
  context->SelectMarker(source);
  const core::Take before = context->take()->lab;
  std::int64_t moved = 0;
  for (int f = first; f <= last; ++f) moved += before.IsPresent(f, source);
  ASSERT_GT(moved, 30);
  QTest::mouseClick(ui.relabel, Qt::LeftButton);
  ASSERT_EQ(context->undo_stack()->count(), 2) << ui.result->text().toStdString();
  EXPECT_EQ(ui.result->text(), QString("relabel LowerLipMid as UpperLipMid %1–%2").arg(first).arg(last));
  const core::Take& after = context->take()->lab;
  for (int f = first; f <= last; ++f) {
    EXPECT_FALSE(after.IsPresent(f, source)) << f;
    EXPECT_EQ(after.flags(f, source), 0) << f;
    if (!before.IsPresent(f, source)) continue;
    EXPECT_EQ(after.Position(f, target), before.Position(f, source)) << f;
    EXPECT_EQ(after.flags(f, target), core::kEdited) << f;
  }
  // Outside the range both markers are as they were.
  EXPECT_EQ(after.Position(first - 1, source), before.Position(first - 1, source));
  EXPECT_EQ(after.Position(last + 1, target), before.Position(last + 1, target));

  context->undo_stack()->undo();
  EXPECT_TRUE(SamplesMatch(context->take()->lab, before));
  context->undo_stack()->undo();
  EXPECT_TRUE(SamplesMatch(context->take()->lab, opened));

  // Confirmed overwriting (what the dialog's Yes does) replaces the target's own samples.
  ASSERT_TRUE(window->cleaning()->Relabel(target, CleaningPanel::Overwrite::kOverwrite));
  EXPECT_EQ(context->take()->lab.Position(first + 5, target), opened.Position(first + 5, source));
  EXPECT_TRUE(window->cleaning()->last_result().contains("overwritten"));
}

TEST(StudioCleaning, AssignsAnUnlabelledTrackToAMarker) {
  TempDir dir;
  sim::SimulationOptions options;
  options.out_dir = dir / "session";
  options.sentences = 1;
  options.emotions = {Emotion::kNeutral};
  options.unlabelled = true;
  options.seed = Seed() + 41;
  sim::Simulate(options);
  const std::string take_id = FirstTake(options.out_dir);
  const core::Take stream = io::ReadTake(options.out_dir / "takes" / take_id / "markers_unlabelled.c3d");

  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, options.out_dir, take_id));
  window->ShowPanel("cleaning");
  StudioContext* context = window->context();
  PanelWidgets ui(window->cleaning());
  ASSERT_TRUE(ui.complete());
  ASSERT_TRUE(context->take()->unlabelled.has_value()) << context->take()->unlabelled_note;
  const int first = 40, last = 79;
  ui.SetRange(first, last);
  ASSERT_TRUE(ui.tracks->isEnabled());
  ASSERT_GT(ui.tracks->count(), 0) << ui.note->text().toStdString();
  // Every listed track has samples in the range, and the list says its span.
  for (const auto& [track, text] : window->cleaning()->ListedTracks()) {
    std::int64_t in_range = 0;
    for (int f = first; f <= last; ++f) in_range += stream.IsPresent(f, track);
    EXPECT_GT(in_range, 0) << text.toStdString();
    EXPECT_TRUE(text.startsWith(QString::fromStdString(stream.marker_names[track]) + "  frames ")) << text.toStdString();
    EXPECT_TRUE(text.contains(QString("(%1 in range)").arg(in_range))) << text.toStdString();
  }
  const int track = ui.tracks->currentData().toInt();

  // Empty a marker over the range, then assign the track to it through the widgets.
  const int target = context->take()->lab.FindMarker("NoseTip");
  ASSERT_GE(target, 0);
  context->SelectMarker(target);
  ASSERT_TRUE(window->cleaning()->Delete());
  const core::Take before = context->take()->lab;
  PanelWidgets::Choose(ui.assign_to, "NoseTip");
  QTest::mouseClick(ui.assign, Qt::LeftButton);
  ASSERT_EQ(context->undo_stack()->count(), 2) << ui.result->text().toStdString();
  EXPECT_TRUE(ui.result->text().startsWith(QString("assign %1 to NoseTip").arg(QString::fromStdString(stream.marker_names[track]))));
  const core::Take& after = context->take()->lab;
  std::int64_t assigned = 0;
  for (int f = first; f <= last; ++f) {
    if (stream.IsPresent(f, track)) {
      ++assigned;
      EXPECT_EQ(after.Position(f, target), stream.Position(f, track)) << f;
      EXPECT_EQ(after.flags(f, target), core::kEdited) << f;
    } else {
      EXPECT_FALSE(after.IsPresent(f, target)) << f;
    }
  }
  EXPECT_GT(assigned, 0);
  context->undo_stack()->undo();
  EXPECT_TRUE(SamplesMatch(context->take()->lab, before));

  // A take without markers_unlabelled.c3d: the control says so and is disabled. (The relabel is
  // still on the stack, unsaved: reopening asks, and the test discards it.)
  fs::remove(options.out_dir / "takes" / take_id / "markers_unlabelled.c3d");
  QSignalSpy opened(context, &StudioContext::TakeOpened);
  MessageBoxAnswerer discard(QMessageBox::Discard);
  context->OpenTake(take_id);
  EXPECT_TRUE(discard.answered());
  ASSERT_TRUE(WaitUntil([&] { return opened.count() > 0 && !context->head_pending(); }));
  EXPECT_FALSE(ui.assign->isEnabled());
  EXPECT_FALSE(ui.tracks->isEnabled());
  EXPECT_TRUE(ui.note->text().contains("no unlabelled trajectories")) << ui.note->text().toStdString();
}

TEST(StudioCleaning, TrimsTheTakeSavesAndReopensIt) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 1, {Emotion::kHappy}, 51);
  const std::string take_id = FirstTake(session);
  const fs::path take_dir = session / "takes" / take_id;
  const auto json_before = nlohmann::json::parse(ReadText(take_dir / "take.json"));
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session, take_id));
  window->ShowPanel("cleaning");
  StudioContext* context = window->context();
  PanelWidgets ui(window->cleaning());
  ASSERT_TRUE(ui.complete());
  const core::Take opened = context->take()->lab;
  const std::int64_t frames = opened.frame_count();
  ASSERT_GT(frames, 100);
  ASSERT_NE(context->labels(), nullptr);
  const double label_offset = context->labels()->source().offset_s, label_scale = context->labels()->source().scale;
  // 60 Hz markers, 30 fps timecode: a first frame of 24 moves the timecode by exactly 12 frames.
  const int first = 24, last = static_cast<int>(frames) - 31;

  ui.SetRange(23, last);
  QTest::mouseClick(ui.trim, Qt::LeftButton);
  EXPECT_TRUE(ui.result->text().contains("timecode")) << ui.result->text().toStdString();
  ui.SetRange(0, static_cast<int>(frames) - 1);
  QTest::mouseClick(ui.trim, Qt::LeftButton);
  EXPECT_TRUE(ui.result->text().contains("whole take")) << ui.result->text().toStdString();
  EXPECT_EQ(context->undo_stack()->count(), 0);
  TakeRecentErrors();

  ui.SetRange(first, last);
  QTest::mouseClick(ui.trim, Qt::LeftButton);
  ASSERT_EQ(context->undo_stack()->count(), 1) << ui.result->text().toStdString();
  const std::int64_t kept = last - first + 1;
  EXPECT_EQ(context->take()->frames(), kept);
  EXPECT_EQ(context->take()->head_pose.rows(), kept);
  EXPECT_EQ(context->take()->lab.Position(0, 0), opened.Position(first, 0));
  EXPECT_NEAR(context->labels()->source().offset_s, label_offset + first / 60.0 * label_scale, 1e-9);
  context->undo_stack()->undo();
  EXPECT_TRUE(SamplesMatch(context->take()->lab, opened));
  EXPECT_NEAR(context->labels()->source().offset_s, label_offset, 1e-12);
  context->undo_stack()->redo();
  EXPECT_EQ(context->take()->frames(), kept);

  bool ok = false;
  QSignalSpy reopened(context, &StudioContext::TakeOpened);
  ASSERT_TRUE(WaitForJob(window->cleaning()->Save(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  // Saving a trim opens the take again from its files (the undo stack is then empty).
  ASSERT_TRUE(WaitUntil([&] { return reopened.count() > 0 && !context->head_pending(); }));
  EXPECT_EQ(context->undo_stack()->count(), 0);
  EXPECT_EQ(context->take()->frames(), kept);

  const core::Take on_disk = io::ReadTake(take_dir / "markers.c3d");
  ASSERT_EQ(on_disk.frame_count(), kept);
  EXPECT_EQ(on_disk.first_frame, opened.first_frame + first);
  for (int m = 0; m < opened.marker_count(); ++m) {
    if (!opened.IsPresent(first, m)) continue;
    EXPECT_EQ(on_disk.Position(0, m), opened.Position(first, m)) << opened.marker_names[m];
  }
  EXPECT_EQ(io::ReadTake(take_dir / "markers_original.c3d").frame_count(), frames);
  const auto json = nlohmann::json::parse(ReadText(take_dir / "take.json"));
  EXPECT_EQ(json["frames"].get<std::int64_t>(), kept);
  EXPECT_EQ(json["first_frame"].get<std::int64_t>(), json_before["first_frame"].get<std::int64_t>() + first);
  EXPECT_NEAR(json["capture_start_s"].get<double>(), json_before["capture_start_s"].get<double>() + first / 60.0, 1e-9);
  const int fps = json_before.value("timecode_fps", 30);
  EXPECT_EQ(prep::TimecodeToFrames(json["timecode"].get<std::string>(), fps),
            prep::TimecodeToFrames(json_before["timecode"].get<std::string>(), fps) + first * fps / 60);
  nlohmann::json entry;
  for (const auto& item : json["history"])
    if (item.value("stage", "") == "studio trim") entry = item;
  ASSERT_TRUE(entry.is_object()) << "no \"studio trim\" history entry";
  EXPECT_EQ(entry["kept_first"].get<int>(), first);
  EXPECT_EQ(entry["kept_last"].get<int>(), last);
  EXPECT_EQ(entry["frames_before"].get<std::int64_t>(), frames);
  for (const auto& gap : json["gaps"]) {
    EXPECT_GE(gap["first_frame"].get<std::int64_t>(), 0);
    EXPECT_LE(gap["first_frame"].get<std::int64_t>() + gap["frames"].get<std::int64_t>(), kept);
  }
  const auto row = acq::Catalog::Open(session).FindTake(take_id);
  ASSERT_TRUE(row);
  EXPECT_EQ(row->frames, kept);
  EXPECT_NEAR(row->duration_s, kept / 60.0, 1e-9);
  // The reopened take's labels sit where the trimmed frame 0 is in their file.
  ASSERT_NE(context->labels(), nullptr);
  EXPECT_NEAR(context->labels()->source().offset_s, label_offset + first / 60.0 * label_scale, 1e-9);
}

// A trim rewrites the take's own labels.TextGrid shifted to the new frame 0, in the file's own
// form: a short-form UTF-16 file with CRLF stays one (Praat's users keep their files as they are).
TEST(StudioCleaning, ATrimKeepsTheTakeLabelFilesForm) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 1, {Emotion::kHappy}, 52);
  const std::string take_id = FirstTake(session);
  const fs::path labels = session / "takes" / take_id / "labels.TextGrid";
  const core::Annotation truth = io::ReadAnnotation(session / "truth" / take_id / "phones.TextGrid");
  std::string text = io::SerializeTextGrid(truth, io::TextGridStyle::kShort), crlf;
  for (char c : text) c == '\n' ? crlf += "\r\n" : crlf += c;
  WriteText(labels, io::EncodeUtf16Le(crlf, true));
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session, take_id));
  ASSERT_NE(window->context()->labels(), nullptr);
  ASSERT_EQ(window->context()->labels()->source().path, labels);
  window->ShowPanel("cleaning");
  PanelWidgets ui(window->cleaning());
  ASSERT_TRUE(ui.complete());
  const int first = 30, last = static_cast<int>(window->context()->take()->frames()) - 31;
  ui.SetRange(first, last);
  QTest::mouseClick(ui.trim, Qt::LeftButton);
  ASSERT_EQ(window->context()->undo_stack()->count(), 1) << ui.result->text().toStdString();
  bool ok = false;
  ASSERT_TRUE(WaitForJob(window->cleaning()->Save(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const std::string bytes = ReadText(labels);
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(bytes.substr(0, 2), std::string("\xFF\xFE")) << "UTF-16 LE with its BOM";
  io::TextEncoding encoding = io::TextEncoding::kUtf8;
  const std::string decoded = io::DecodeText(bytes, labels.string(), &encoding);
  EXPECT_EQ(encoding, io::TextEncoding::kUtf16Le);
  EXPECT_NE(decoded.find("\r\n"), std::string::npos) << "CRLF kept";
  EXPECT_EQ(decoded.find("xmin ="), std::string::npos) << "short form kept";
  // And shifted: every phone that started after the cut starts `first` frames earlier.
  const core::Annotation after = io::ReadAnnotation(labels);
  const core::LabelTier* phones = after.FindTier("phones");
  ASSERT_NE(phones, nullptr);
  int compared = 0;
  for (const core::Interval& phone : truth.FindTier("phones")->intervals) {
    if (phone.start_s <= first / 60.0 + 1e-3 || phone.label.empty() || phone.label == "_") continue;
    const auto found = std::find_if(phones->intervals.begin(), phones->intervals.end(), [&](const core::Interval& p) {
      return p.label == phone.label && std::abs(p.start_s - (phone.start_s - first / 60.0)) < 1e-6;
    });
    EXPECT_NE(found, phones->intervals.end()) << phone.label << " at " << phone.start_s;
    ++compared;
  }
  EXPECT_GT(compared, 10);
}

}  // namespace
}  // namespace facecap::test

// Praat-grade label editing in the studio (issue 19, "Labels"): each edit kind saved, reopened and
// undone back to the same bytes, replayed from the crash journal; the timeline's Praat gestures
// driven by QTest (Enter, Delete, Alt+Backspace, the tier menu and its dialogs, Alt+arrows,
// Ctrl+N/A/I/O, Tab, a ruler drag); Praat itself reading the edited file; play selection asking
// for exactly the selected samples. The edits as data are viewer_label_edits_test.cpp.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>

#include <gtest/gtest.h>
#include <QApplication>
#include <QContextMenuEvent>
#include <QInputDialog>
#include <QLineEdit>
#include <QMenu>
#include <QTest>
#include <QTimer>
#include <QUndoStack>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "core/io/textgrid.h"
#include "tests/test_support.h"
#include "tests/viewer/label_test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/audio_playback.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_panel.h"
#include "viewer/edit_journal.h"
#include "viewer/error_report.h"
#include "viewer/label_history.h"
#include "viewer/main_window.h"
#include "viewer/playback_clock.h"
#include "viewer/studio_context.h"
#include "viewer/timeline_panel.h"
#include "viewer/timeline_tracks.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Annotation;
using core::Emotion;
using core::LabelTier;
using core::TierKind;
using namespace facecap::viewer;

// ---------------------------------------------------------------------------------------------
// The studio.

constexpr const char* kTakeA = "s001-happy-1";
constexpr const char* kTakeB = "s002-happy-1";

const fs::path& Pristine() {
  static TempDir dir;
  static const fs::path session = SimulateSession(dir / "session", 2, {Emotion::kHappy}, 503);
  return session;
}

bool WaitForTake(StudioContext* context, const std::string& id) {
  return WaitUntil([&] { return context->take() && context->take()->id == id && !context->head_pending(); });
}

class Labels : public testing::Test {
 protected:
  void SetUp() override {
    fs::copy(Pristine(), dir_ / "session", fs::copy_options::recursive);
    session_ = dir_ / "session";
    window_ = ShownWindow();
    ASSERT_TRUE(OpenSessionAndTake(*window_, session_, kTakeA));
    label_file_ = session_ / "labels" / "session.TextGrid";
    ASSERT_NE(context()->labels(), nullptr);
    ASSERT_EQ(context()->labels()->source().path, label_file_);
    TakeRecentErrors();
  }
  void TearDown() override { window_.reset(); }

  StudioContext* context() { return window_->context(); }
  TimelinePanel* timeline() { return window_->timeline(); }
  TimelineTracks* tracks() { return window_->timeline()->tracks(); }
  const TakeLabels& labels() { return *context()->labels(); }
  const Annotation& held() { return context()->labels()->annotation(); }
  const LabelTier& FileTier(const std::string& name) {
    const LabelTier* tier = held().FindTier(name);
    EXPECT_TRUE(tier) << name;
    static const LabelTier none;
    return tier ? *tier : none;
  }
  // A phones interval in the middle of the take at least 60 ms long (file index).
  int MiddlePhone() {
    const auto& intervals = FileTier("phones").intervals;
    const double duration = context()->take()->lab.duration_s();
    for (int k = 0; k < static_cast<int>(intervals.size()); ++k) {
      const double t0 = labels().ToTake(intervals[k].start_s), t1 = labels().ToTake(intervals[k].end_s);
      if (t0 > 0.4 * duration && t1 < duration - 0.3 && intervals[k].end_s - intervals[k].start_s > 0.06) return k;
    }
    return -1;
  }
  double TakeStart(const std::string& tier, int k) { return labels().ToTake(FileTier(tier).intervals[k].start_s); }
  double TakeEnd(const std::string& tier, int k) { return labels().ToTake(FileTier(tier).intervals[k].end_s); }
  void Save() {
    bool ok = false;
    ASSERT_TRUE(WaitForJob(window_->cleaning()->Save(), &ok));
    ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  }
  void Reopen() {
    context()->OpenTake(kTakeB);
    ASSERT_TRUE(WaitForTake(context(), kTakeB));
    context()->OpenTake(kTakeA);
    ASSERT_TRUE(WaitForTake(context(), kTakeA));
  }
  // The view around take time [t0, t1], so gestures land on exact pixels.
  void ViewAround(double t0, double t1) {
    context()->SetViewRange(t0, t1);
    QApplication::processEvents();
  }
  QPoint At(const QString& row, double t_s) {
    return {static_cast<int>(std::lround(tracks()->TimeToX(t_s))), tracks()->RowCentre(row)};
  }

  TempDir dir_;
  fs::path session_, label_file_;
  std::unique_ptr<MainWindow> window_;
};

TEST_F(Labels, EveryEditKindIsSavedHeldAfterReopeningAndUndoneBackToTheSameBytes) {
  const int k = MiddlePhone();
  ASSERT_GE(k, 0);
  const double mid = 0.5 * (TakeStart("phones", k) + TakeEnd("phones", k));
  const int phones_before = static_cast<int>(FileTier("phones").intervals.size());
  const std::size_t tiers_before = held().tiers.size();
  std::vector<std::string> bytes{ReadText(label_file_)};
  // Each edit, then what the saved file must hold.
  const std::vector<std::pair<std::function<bool()>, std::function<void(const Annotation&)>>> steps{
      {[&] { return timeline()->AddBoundary("phones", mid); },
       [&](const Annotation& a) {
         EXPECT_EQ(a.FindTier("phones")->intervals.size(), static_cast<std::size_t>(phones_before + 1));
         EXPECT_DOUBLE_EQ(a.FindTier("phones")->intervals[k].end_s, labels().ToFile(mid));
         EXPECT_EQ(a.FindTier("phones")->intervals[k + 1].label, "");
       }},
      {[&] { return timeline()->RemoveBoundary("phones", k + 1); },  // the new interval's right end
       [&](const Annotation& a) { EXPECT_EQ(a.FindTier("phones")->intervals.size(), static_cast<std::size_t>(phones_before)); }},
      {[&] { return timeline()->RenameTier("words", "orth"); },
       [&](const Annotation& a) {
         EXPECT_TRUE(a.FindTier("orth"));
         EXPECT_FALSE(a.FindTier("words"));
       }},
      {[&] { return timeline()->InsertTier(static_cast<int>(tiers_before), "tones", TierKind::kPoint); },
       [&](const Annotation& a) {
         ASSERT_EQ(a.tiers.size(), tiers_before + 1);
         EXPECT_EQ(a.tiers.back().name, "tones");
         EXPECT_EQ(a.tiers.back().kind, TierKind::kPoint);
         EXPECT_EQ(a.tiers.back().start_s, a.start_s);
         EXPECT_EQ(a.tiers.back().end_s, a.end_s);
       }},
      {[&] { return timeline()->AddPoint("tones", mid, "H*"); },
       [&](const Annotation& a) {
         ASSERT_EQ(a.FindTier("tones")->points.size(), 1u);
         EXPECT_DOUBLE_EQ(a.FindTier("tones")->points[0].time_s, labels().ToFile(mid));
       }},
      {[&] { return timeline()->AddPoint("tones", mid + 0.2, "L%"); },
       [&](const Annotation& a) { EXPECT_EQ(a.FindTier("tones")->points.size(), 2u); }},
      {[&] { return timeline()->MovePoint("tones", 0, mid - 0.1); },
       [&](const Annotation& a) { EXPECT_DOUBLE_EQ(a.FindTier("tones")->points[0].time_s, labels().ToFile(mid - 0.1)); }},
      {[&] { return timeline()->EditPointLabel("tones", 1, "L-L%"); },
       [&](const Annotation& a) { EXPECT_EQ(a.FindTier("tones")->points[1].label, "L-L%"); }},
      {[&] { return timeline()->RemovePoint("tones", 0); },
       [&](const Annotation& a) {
         ASSERT_EQ(a.FindTier("tones")->points.size(), 1u);
         EXPECT_EQ(a.FindTier("tones")->points[0].label, "L-L%");
       }},
      {[&] { return timeline()->InsertTier(0, "notes", TierKind::kInterval); },
       [&](const Annotation& a) {
         EXPECT_EQ(a.tiers[0].name, "notes");
         ASSERT_EQ(a.tiers[0].intervals.size(), 1u);
         EXPECT_EQ(a.tiers[0].intervals[0].start_s, a.start_s);
         EXPECT_EQ(a.tiers[0].intervals[0].end_s, a.end_s);
       }},
      {[&] { return timeline()->RemoveTier("phones"); }, [&](const Annotation& a) { EXPECT_FALSE(a.FindTier("phones")); }},
  };
  for (std::size_t s = 0; s < steps.size(); ++s) {
    SCOPED_TRACE("step " + std::to_string(s));
    ASSERT_TRUE(steps[s].first()) << TakeRecentErrors().join("; ").toStdString();
    Save();
    const Annotation saved = io::ReadAnnotation(label_file_);
    steps[s].second(saved);
    EXPECT_EQ(CanonicalLabels(saved), CanonicalLabels(held()));
    bytes.push_back(ReadText(label_file_));
  }
  Reopen();
  QUndoStack* stack = context()->undo_stack();
  ASSERT_EQ(stack->count(), static_cast<int>(steps.size())) << "every saved edit is back on the stack";
  EXPECT_EQ(stack->undoText(), "remove tier \"phones\" (saved)");
  EXPECT_EQ(CanonicalLabels(held()), CanonicalLabels(io::ReadAnnotation(label_file_)));
  for (std::size_t s = steps.size(); s-- > 0;) {
    SCOPED_TRACE("undo of step " + std::to_string(s));
    context()->Undo();
    Save();
    EXPECT_EQ(ReadText(label_file_), bytes[s]) << "the file as it was before the edit, byte for byte";
  }
}

// Answers the menus and input dialogs the timeline opens (both run their own event loops): picks
// the menu item named `action` and types `text` into the dialog.
class PopupAnswerer {
 public:
  PopupAnswerer(QString action, QString text) : action_(std::move(action)), text_(std::move(text)) {
    QObject::connect(&timer_, &QTimer::timeout, [this] { Poll(); });
    timer_.start(20);
  }
  bool menu_answered = false, dialog_answered = false;
  QString dialog_label;

 private:
  void Poll() {
    if (auto* menu = qobject_cast<QMenu*>(QApplication::activePopupWidget()); menu && !menu_answered) {
      if (QAction* action = menu->findChild<QAction*>(action_)) {
        menu_answered = true;
        menu->setActiveAction(action);
        QTest::keyClick(menu, Qt::Key_Return);
      }
    } else if (auto* dialog = qobject_cast<QInputDialog*>(QApplication::activeModalWidget()); dialog && !dialog_answered) {
      dialog_answered = true;
      dialog_label = dialog->labelText();
      dialog->setTextValue(text_);
      dialog->accept();
    }
  }
  QString action_, text_;
  QTimer timer_;
};

void OpenContextMenu(QWidget* widget, QPoint at) {
  QContextMenuEvent event(QContextMenuEvent::Mouse, at, widget->mapToGlobal(at));
  QApplication::sendEvent(widget, &event);
}

TEST_F(Labels, PraatGesturesAddAndRemoveBoundariesRenameAndInsertTiersAndNavigate) {
  const int k = MiddlePhone();
  ASSERT_GE(k, 0);
  const double t0 = TakeStart("phones", k), t1 = TakeEnd("phones", k);
  ViewAround(t0 - 0.3, t1 + 0.3);
  TimelineTracks* tracks = this->tracks();
  tracks->setFocus();
  const int phones_before = static_cast<int>(FileTier("phones").intervals.size());

  // A click inside the interval: the tier is selected, the cursor is there, the interval selected.
  const double cut = t0 + 0.4 * (t1 - t0);
  QTest::mouseClick(tracks, Qt::LeftButton, Qt::NoModifier, At("phones", cut));
  EXPECT_EQ(tracks->selected_tier(), tracks->TierRow("phones"));
  EXPECT_NEAR(tracks->cursor_s(), cut, (t1 - t0) / 50);
  EXPECT_NEAR(context()->time_selection().t0_s, t0, 1e-9);
  EXPECT_NEAR(context()->time_selection().t1_s, t1, 1e-9);
  // Enter: a boundary at the cursor.
  const double cursor = tracks->cursor_s();
  QTest::keyClick(tracks, Qt::Key_Return);
  ASSERT_EQ(context()->undo_stack()->count(), 1) << TakeRecentErrors().join("; ").toStdString();
  ASSERT_EQ(FileTier("phones").intervals.size(), static_cast<std::size_t>(phones_before + 1));
  EXPECT_DOUBLE_EQ(FileTier("phones").intervals[k].end_s, labels().ToFile(cursor));
  // A click on the new boundary selects it; Delete removes it; Alt+Backspace works as well.
  QTest::mouseClick(tracks, Qt::LeftButton, Qt::NoModifier, At("phones", cursor));
  EXPECT_EQ(context()->undo_stack()->count(), 1) << "a click on a boundary does not move it";
  QTest::keyClick(tracks, Qt::Key_Delete);
  ASSERT_EQ(context()->undo_stack()->count(), 2);
  EXPECT_EQ(FileTier("phones").intervals.size(), static_cast<std::size_t>(phones_before));
  context()->Undo();
  QTest::mouseClick(tracks, Qt::LeftButton, Qt::NoModifier, At("phones", cursor));
  QTest::keyClick(tracks, Qt::Key_Backspace, Qt::AltModifier);
  EXPECT_EQ(FileTier("phones").intervals.size(), static_cast<std::size_t>(phones_before));

  // A click inside an interval drops a boundary's selection: Delete then removes nothing.
  const int count_now = context()->undo_stack()->count();
  QTest::mouseClick(tracks, Qt::LeftButton, Qt::NoModifier, At("phones", t1));
  QTest::mouseClick(tracks, Qt::LeftButton, Qt::NoModifier, At("phones", 0.5 * (t0 + t1)));
  QTest::keyClick(tracks, Qt::Key_Delete);
  EXPECT_EQ(context()->undo_stack()->count(), count_now);

  // Alt+Right: the next interval is selected and the cursor goes to its start.
  QTest::mouseClick(tracks, Qt::LeftButton, Qt::NoModifier, At("phones", 0.5 * (t0 + t1)));
  QTest::keyClick(tracks, Qt::Key_Right, Qt::AltModifier);
  EXPECT_DOUBLE_EQ(context()->time_selection().t0_s, TakeStart("phones", k + 1));
  EXPECT_DOUBLE_EQ(context()->time_selection().t1_s, TakeEnd("phones", k + 1));
  EXPECT_DOUBLE_EQ(tracks->cursor_s(), TakeStart("phones", k + 1));
  QTest::keyClick(tracks, Qt::Key_Left, Qt::AltModifier);
  EXPECT_DOUBLE_EQ(context()->time_selection().t0_s, t0);
  // Ctrl+N: the view is the selection; Ctrl+A all of the take; Ctrl+I / Ctrl+O halve and double.
  QTest::keyClick(tracks, Qt::Key_N, Qt::ControlModifier);
  EXPECT_DOUBLE_EQ(context()->view_range().t0_s, context()->time_selection().t0_s);
  EXPECT_DOUBLE_EQ(context()->view_range().t1_s, context()->time_selection().t1_s);
  QTest::keyClick(tracks, Qt::Key_A, Qt::ControlModifier);
  EXPECT_DOUBLE_EQ(context()->view_range().t0_s, 0.0);
  EXPECT_DOUBLE_EQ(context()->view_range().t1_s, context()->duration_s());
  QTest::keyClick(tracks, Qt::Key_I, Qt::ControlModifier);
  EXPECT_NEAR(context()->view_range().t1_s - context()->view_range().t0_s, 0.5 * context()->duration_s(), 1e-9);
  QTest::keyClick(tracks, Qt::Key_O, Qt::ControlModifier);
  EXPECT_NEAR(context()->view_range().t1_s - context()->view_range().t0_s, context()->duration_s(), 1e-9);

  // The tier title's menu: rename "words" through the dialog.
  const int undo_before = context()->undo_stack()->count();
  {
    PopupAnswerer answer("rename_tier", "orth");
    OpenContextMenu(tracks, QPoint(20, tracks->RowCentre("words")));
    ASSERT_TRUE(WaitUntil([&] { return answer.dialog_answered; }, 5000));
    EXPECT_EQ(answer.dialog_label, "New name of tier \"words\":");
  }
  EXPECT_TRUE(WaitUntil([&] { return held().FindTier("orth") != nullptr; }, 5000));
  EXPECT_EQ(context()->undo_stack()->count(), undo_before + 1);
  EXPECT_EQ(context()->undo_stack()->undoText(), "rename tier \"words\" to \"orth\"");
  EXPECT_GE(tracks->RowCentre("orth"), 0);
  // Insert a point tier after phones, then Enter adds a point at the cursor in it.
  {
    PopupAnswerer answer("insert_point_tier", "tones");
    OpenContextMenu(tracks, QPoint(20, tracks->RowCentre("phones")));
    ASSERT_TRUE(WaitUntil([&] { return answer.dialog_answered; }, 5000));
  }
  ASSERT_TRUE(WaitUntil([&] { return held().FindTier("tones") != nullptr; }, 5000));
  const LabelTier& tones = FileTier("tones");
  EXPECT_EQ(tones.kind, TierKind::kPoint);
  EXPECT_EQ(&tones - held().tiers.data(), (held().FindTier("phones") - held().tiers.data()) + 1) << "right after phones";
  ViewAround(t0 - 0.3, t1 + 0.3);
  ASSERT_GE(tracks->RowCentre("tones"), 0);
  QTest::mouseClick(tracks, Qt::LeftButton, Qt::NoModifier, At("tones", cut));
  EXPECT_EQ(tracks->selected_tier(), tracks->TierRow("tones"));
  QTest::keyClick(tracks, Qt::Key_Return);
  ASSERT_EQ(FileTier("tones").points.size(), 1u);
  EXPECT_DOUBLE_EQ(FileTier("tones").points[0].time_s, labels().ToFile(tracks->cursor_s()));
  // Double-click on the point edits its label.
  QTest::mouseDClick(tracks, Qt::LeftButton, Qt::NoModifier, At("tones", tracks->cursor_s()));
  auto* editor = tracks->findChild<QLineEdit*>("label_editor");
  ASSERT_TRUE(editor && editor->isVisible());
  editor->setText("H*");
  QTest::keyClick(editor, Qt::Key_Return);
  EXPECT_EQ(FileTier("tones").points[0].label, "H*");
  // A second point and a time selection over both, for the screenshot of the label editing.
  tracks->SetCursor(cut + 0.12);
  QTest::keyClick(tracks, Qt::Key_Return);
  ASSERT_EQ(FileTier("tones").points.size(), 2u);
  context()->SetTimeSelection(t0, t1 + 0.05);
  QApplication::processEvents();
  SaveWindowShot(*window_, "labels_point_tier_selection");
  EXPECT_TRUE(TakeRecentErrors().isEmpty()) << TakeRecentErrors().join("; ").toStdString();
}

TEST_F(Labels, PlaySelectionAsksForExactlyTheSelectedSamplesAndStopsAtItsEnd) {
  const TakeAudio* audio = context()->audio();
  ASSERT_TRUE(audio && audio->speech) << "the simulated take has speech";
  const SpeechPcm& speech = *audio->speech;
  const double t0 = 0.4321, t1 = 0.9876;
  context()->SetTimeSelection(t0, t1);
  timeline()->PlaySelection();
  const SampleRange expected{std::llround((t0 - speech.start_s) * speech.rate_hz), std::llround((t1 - speech.start_s) * speech.rate_hz)};
  EXPECT_EQ(timeline()->audio()->requested_range(), expected);
  EXPECT_TRUE(timeline()->clock()->playing());
  ASSERT_TRUE(WaitUntil([&] { return !timeline()->clock()->playing(); }, 10000)) << "stops at the selection's end";
  const double rate = context()->take()->rate_hz();
  EXPECT_GE(context()->frame() / rate, t1 - 1.0 / rate) << "not before the selection's last frame";
  // Tab in the tracks plays the selection too (a new one).
  context()->SetTimeSelection(1.0, 1.25);
  tracks()->setFocus();
  QTest::keyClick(tracks(), Qt::Key_Tab);
  EXPECT_EQ(timeline()->audio()->requested_range(),
            (SampleRange{std::llround((1.0 - speech.start_s) * speech.rate_hz), std::llround((1.25 - speech.start_s) * speech.rate_hz)}));
  timeline()->Pause();
  // A drag in the ruler selects a stretch of time, shaded in every row.
  context()->SetViewRange(0.0, 2.0);
  QApplication::processEvents();
  const int y = tracks()->RowCentre("ruler");
  const QPoint from(static_cast<int>(std::lround(tracks()->TimeToX(0.5))), y), to(static_cast<int>(std::lround(tracks()->TimeToX(1.5))), y);
  QTest::mousePress(tracks(), Qt::LeftButton, Qt::NoModifier, from);
  QMouseEvent move(QEvent::MouseMove, QPointF(to), tracks()->mapToGlobal(QPointF(to)), Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(tracks(), &move);
  QTest::mouseRelease(tracks(), Qt::LeftButton, Qt::NoModifier, to);
  EXPECT_NEAR(context()->time_selection().t0_s, tracks()->XToTime(from.x()), 1e-9);
  EXPECT_NEAR(context()->time_selection().t1_s, tracks()->XToTime(to.x()), 1e-9);
}

TEST_F(Labels, TheCrashJournalReplaysTheNewKindsAndTheyStayUndoable) {
  const std::string original = CanonicalLabels(held());
  const int k = MiddlePhone();
  ASSERT_GE(k, 0);
  const double mid = 0.5 * (TakeStart("phones", k) + TakeEnd("phones", k));
  ASSERT_TRUE(timeline()->AddBoundary("phones", mid));
  ASSERT_TRUE(timeline()->RenameTier("words", "orth"));
  ASSERT_TRUE(timeline()->InsertTier(1, "tones", TierKind::kPoint));
  ASSERT_TRUE(timeline()->AddPoint("tones", mid, "H*"));
  ASSERT_TRUE(timeline()->RemoveTier("orth"));
  const std::string edited = CanonicalLabels(held());
  const fs::path journal = session_ / "takes" / kTakeA / kEditJournalFileName;
  ASSERT_TRUE(fs::exists(journal));
  const std::string journal_bytes = ReadText(journal);  // what a killed studio would leave
  // Back to the files' state (the studio drops the journal), then the journal put back as after a crash.
  context()->undo_stack()->setIndex(0);
  ASSERT_TRUE(WaitUntil([&] { return !fs::exists(journal); }, 5000));
  context()->OpenTake(kTakeB);
  ASSERT_TRUE(WaitForTake(context(), kTakeB));
  WriteText(journal, journal_bytes);
  MessageBoxAnswerer restore("restore", "labels_restore_offer");
  context()->OpenTake(kTakeA);
  ASSERT_TRUE(WaitUntil([&] { return restore.answered() && context()->take() && context()->take()->id == kTakeA &&
                                     context()->undo_stack()->count() == 5; }))
      << TakeRecentErrors().join("; ").toStdString();
  EXPECT_EQ(CanonicalLabels(held()), edited);
  EXPECT_EQ(context()->undo_stack()->undoText(), "remove tier \"orth\"");
  context()->undo_stack()->setIndex(0);
  EXPECT_EQ(CanonicalLabels(held()), original);
  context()->undo_stack()->setIndex(5);
  EXPECT_EQ(CanonicalLabels(held()), edited);
}

TEST_F(Labels, PraatReadsTheFileAfterBoundaryTierAndPointEdits) {
  if (!PraatOnPath()) GTEST_SKIP() << "praat is not on PATH (run.sh installs it): the Praat round trip is skipped";
  const int k = MiddlePhone();
  ASSERT_GE(k, 0);
  const double mid = 0.5 * (TakeStart("phones", k) + TakeEnd("phones", k));
  ASSERT_TRUE(timeline()->AddBoundary("phones", mid));
  ASSERT_TRUE(timeline()->RemoveBoundary("phones", k - 1));
  ASSERT_TRUE(timeline()->RenameTier("phones", "segments"));
  ASSERT_TRUE(timeline()->InsertTier(1, "tones", TierKind::kPoint));
  ASSERT_TRUE(timeline()->AddPoint("tones", mid, "H*"));
  ASSERT_TRUE(timeline()->AddPoint("tones", mid + 0.25, "L%"));
  ASSERT_TRUE(timeline()->InsertTier(0, "notes", TierKind::kInterval));
  ASSERT_TRUE(timeline()->AddBoundary("notes", mid));
  Save();
  std::string report;
  const Annotation seen = PraatReads(label_file_, &report);
  ExpectPraatSees(held(), seen, report);
  ASSERT_EQ(seen.tiers.size(), 4u);
  EXPECT_EQ(seen.tiers[0].name, "notes");
  EXPECT_EQ(seen.tiers[0].intervals.size(), 2u);
  EXPECT_EQ(seen.tiers[2].name, "tones");
  EXPECT_EQ(seen.tiers[2].kind, TierKind::kPoint);
  ASSERT_EQ(seen.tiers[2].points.size(), 2u);
  EXPECT_EQ(seen.tiers[2].points[1].label, "L%");
  EXPECT_NEAR(seen.tiers[2].points[0].time_s, labels().ToFile(mid), 1e-9);
}

}  // namespace
}  // namespace facecap::test

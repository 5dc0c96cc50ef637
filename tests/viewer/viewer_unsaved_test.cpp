// A studio that never loses work, driven through its real widgets under xvfb: a modified take shows
// it (title, windowModified, its browser row, the status line, the Save actions); leaving it — a
// double-click on another take in the browser, a marker file, another session, Ctrl+Q, the
// window's close, an application quit — asks Save / Discard / Cancel, and each answer does what it
// says to the files (read back byte for byte and through take.json); saved label edits stay
// undoable after the take is reopened, with the aligner's bytes kept in labels/studio_originals/;
// and "Revert to recorded" gives back markers.c3d byte for byte, the timing, the labels, and is
// refused with its reason where it cannot be done. The crash journal is tested in
// viewer_journal_test.cpp.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <QAction>
#include <QApplication>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableView>
#include <QTimer>
#include <QTest>
#include <QUndoStack>
#include <nlohmann/json.hpp>

#include "acquisition/catalog/catalog.h"
#include "core/io/registry.h"
#include "core/io/textgrid.h"
#include "core/take_info.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_panel.h"
#include "viewer/edit_journal.h"
#include "viewer/error_report.h"
#include "viewer/label_history.h"
#include "viewer/main_window.h"
#include "viewer/session_browser.h"
#include "viewer/studio_context.h"
#include "viewer/takes_table_model.h"
#include "viewer/timeline_panel.h"
#include "viewer/unsaved_edits.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

constexpr const char* kTakeA = "s001-happy-1";
constexpr const char* kTakeB = "s002-happy-1";

const fs::path& Pristine() {
  static TempDir dir;
  static const fs::path session = SimulateSession(dir / "session", 2, {Emotion::kHappy}, 301);
  return session;
}

class Unsaved : public testing::Test {
 protected:
  void SetUp() override {
    fs::copy(Pristine(), dir_ / "session", fs::copy_options::recursive);
    session_ = dir_ / "session";
    window_ = ShownWindow();
    ASSERT_TRUE(OpenSessionAndTake(*window_, session_, kTakeA));
    take_dir_ = session_ / "takes" / kTakeA;
    label_file_ = session_ / "labels" / "session.TextGrid";
    ASSERT_NE(context()->labels(), nullptr);
    ASSERT_EQ(context()->labels()->source().path, label_file_);
  }
  void TearDown() override { window_.reset(); }

  StudioContext* context() { return window_->context(); }
  UnsavedEdits* unsaved() { return context()->unsaved(); }
  const core::Take& lab() { return context()->take()->lab; }
  fs::path journal() const { return take_dir_ / kEditJournalFileName; }
  std::map<std::string, std::string> Files() {
    auto files = FileSnapshot(take_dir_);
    for (auto& [name, bytes] : FileSnapshot(session_ / "labels")) files["labels/" + name] = bytes;
    return files;
  }

  // A facial marker with samples in every frame of [first, last].
  int PresentMarker(std::int64_t first, std::int64_t last) {
    for (int m = 0; m < lab().marker_count(); ++m) {
      bool all = true;
      for (std::int64_t f = first; f <= last && all; ++f) all = lab().IsPresent(f, m);
      if (all) return m;
    }
    return -1;
  }
  // A phone boundary in the middle of the take with room to move 20 ms either way.
  int MiddleBoundary() {
    const core::LabelTier* phones = context()->labels()->annotation().FindTier("phones");
    const TakeLabels& labels = *context()->labels();
    // (The file holds the whole session recording: most of its intervals are other takes'.)
    for (int k = 0; k + 1 < static_cast<int>(phones->intervals.size()); ++k) {
      const auto& left = phones->intervals[k];
      const auto& right = phones->intervals[k + 1];
      const double t = labels.ToTake(left.end_s);
      if (t > 0.2 && t < lab().duration_s() - 0.2 && left.end_s - left.start_s > 0.05 && right.end_s - right.start_s > 0.05) return k;
    }
    return -1;
  }
  double BoundaryInMemory(int k) { return context()->labels()->annotation().FindTier("phones")->intervals[k].end_s; }

  // A marker edit through the cleaning panel and a label edit through the timeline, as a user
  // makes them. Returns false (test failed) when they could not be made.
  void MakeEdits(int* marker, int* boundary) {
    *marker = PresentMarker(100, 140);
    ASSERT_GE(*marker, 0);
    context()->SelectMarker(*marker);
    window_->cleaning()->SetRange(100, 141);
    ASSERT_TRUE(window_->cleaning()->Delete());
    *boundary = MiddleBoundary();
    ASSERT_GE(*boundary, 0);
    const double t = context()->labels()->ToTake(BoundaryInMemory(*boundary));
    window_->timeline()->MoveBoundary("phones", *boundary, t + 0.015);
    ASSERT_EQ(context()->undo_stack()->count(), 2);
  }

  TempDir dir_;
  fs::path session_, take_dir_, label_file_;
  std::unique_ptr<MainWindow> window_;
};

// Opens `id` the way a user does: a double-click on its row in the session browser.
void DoubleClickTake(MainWindow& window, const std::string& id) {
  window.ShowPanel("browser");
  SessionBrowser* browser = window.browser();
  const QModelIndex index = browser->proxy()->mapFromSource(browser->model()->index(browser->model()->FindRow(id), 0));
  ASSERT_TRUE(index.isValid()) << id;
  QTableView* table = browser->table();
  table->scrollTo(index);
  const QPoint at = table->visualRect(index).center();
  QTest::mouseClick(table->viewport(), Qt::LeftButton, Qt::NoModifier, at);
  QTest::mouseDClick(table->viewport(), Qt::LeftButton, Qt::NoModifier, at);
}

bool WaitForTake(StudioContext* context, const std::string& id) {
  return WaitUntil([&] { return context->take() && context->take()->id == id && !context->head_pending(); });
}

TEST_F(Unsaved, TheModifiedStateShowsInTheTitleTheBrowserRowTheStatusLineAndTheSaveActions) {
  auto* save_button = window_->cleaning()->findChild<QPushButton*>("save_take");
  ASSERT_TRUE(save_button);
  EXPECT_FALSE(window_->isWindowModified());
  EXPECT_FALSE(window_->save_action()->isEnabled());
  EXPECT_FALSE(save_button->isEnabled());
  EXPECT_TRUE(window_->windowTitle().endsWith(QString(kTakeA) + "[*]")) << window_->windowTitle().toStdString();
  const QModelIndex row = window_->browser()->model()->index(window_->browser()->model()->FindRow(kTakeA), TakesTableModel::kId);
  EXPECT_EQ(row.data().toString(), kTakeA);

  int marker = 0, boundary = 0;
  ASSERT_NO_FATAL_FAILURE(MakeEdits(&marker, &boundary));
  EXPECT_TRUE(window_->isWindowModified());
  EXPECT_TRUE(window_->save_action()->isEnabled());
  EXPECT_TRUE(save_button->isEnabled());
  EXPECT_EQ(row.data().toString(), QString(kTakeA) + " *");
  EXPECT_TRUE(row.data(Qt::FontRole).value<QFont>().bold());
  EXPECT_EQ(window_->unsaved_label()->text(), QString(kTakeA) + ": 2 unsaved changes");
  // The status bar lays the longer line out on its next turn of the event loop.
  WaitUntil([&] { return window_->unsaved_label()->width() >= window_->unsaved_label()->sizeHint().width(); }, 5000);
  SaveWindowShot(*window_, "unsaved_modified_take");

  // Undo back to the take as opened: not modified; redo: modified again.
  context()->undo_stack()->setIndex(0);
  EXPECT_FALSE(window_->isWindowModified());
  EXPECT_EQ(row.data().toString(), kTakeA);
  EXPECT_TRUE(window_->unsaved_label()->text().isEmpty());
  EXPECT_FALSE(window_->save_action()->isEnabled());
  context()->undo_stack()->redo();
  EXPECT_EQ(window_->unsaved_label()->text(), QString(kTakeA) + ": 1 unsaved change");
  EXPECT_TRUE(window_->isWindowModified());
}

TEST_F(Unsaved, CancelKeepsTheTakeOpenWithItsEditsOnEveryPathThatWouldLeaveIt) {
  int marker = 0, boundary = 0;
  ASSERT_NO_FATAL_FAILURE(MakeEdits(&marker, &boundary));
  const core::Take edited = lab();
  const double moved = BoundaryInMemory(boundary);
  const auto files = Files();
  ASSERT_TRUE(fs::exists(journal()));

  const auto still_there = [&](const std::string& path) {
    EXPECT_EQ(context()->take()->id, kTakeA) << path;
    EXPECT_TRUE(SamplesMatch(lab(), edited)) << path;
    EXPECT_EQ(BoundaryInMemory(boundary), moved) << path;
    EXPECT_EQ(context()->undo_stack()->index(), 2) << path;
    EXPECT_TRUE(window_->isWindowModified()) << path;
    EXPECT_TRUE(fs::exists(journal())) << path;
  };
  {
    MessageBoxAnswerer cancel(QMessageBox::Cancel, "unsaved_prompt");
    DoubleClickTake(*window_, kTakeB);
    ASSERT_TRUE(cancel.answered());
    EXPECT_EQ(cancel.object_name(), "unsaved_prompt");
    EXPECT_EQ(cancel.text(), QString("Take %1 has 2 unsaved changes.").arg(kTakeA));
    EXPECT_EQ(cancel.informative(), QString("Save them before opening take %1?").arg(kTakeB));
    for (const char* button : {"Save", "Discard", "Cancel"})
      EXPECT_TRUE(cancel.buttons().filter(button).size() == 1) << button << " in " << cancel.buttons().join(", ").toStdString();
    QTest::qWait(50);  // a load would have started by now; none may
    still_there("browser");
    // The browser's selection goes back to the take that stayed open.
    EXPECT_EQ(window_->browser()->SelectedTakes(), std::vector<std::string>{kTakeA});
  }
  {
    MessageBoxAnswerer cancel(QMessageBox::Cancel);
    EXPECT_EQ(context()->OpenTakeFile(session_ / "takes" / kTakeB / "markers.c3d"), nullptr);  // File ▸ Open marker file…
    EXPECT_TRUE(cancel.answered());
    still_there("marker file");
  }
  {
    MessageBoxAnswerer cancel(QMessageBox::Cancel);
    EXPECT_FALSE(context()->OpenSession(Pristine()));  // File ▸ Open session…, the command line
    EXPECT_TRUE(cancel.answered());
    EXPECT_EQ(context()->session()->dir(), session_);
    still_there("session");
  }
  {
    MessageBoxAnswerer cancel(QMessageBox::Cancel);
    QString error;
    EXPECT_FALSE(context()->CreateSession(dir_ / "new", core::SessionInfo{}, {}, &error));  // the New session dialog
    EXPECT_TRUE(cancel.answered());
    EXPECT_FALSE(fs::exists(dir_ / "new"));
    EXPECT_TRUE(error.contains("unsaved changes were kept")) << error.toStdString();
    still_there("new session");
  }
  EXPECT_EQ(Files(), files) << "Cancel must not write anything";
}

TEST_F(Unsaved, DiscardDropsTheEditsAndTheirJournalAndLeavesTheFilesByteIdentical) {
  const auto before = Files();
  int marker = 0, boundary = 0;
  ASSERT_NO_FATAL_FAILURE(MakeEdits(&marker, &boundary));
  ASSERT_TRUE(fs::exists(journal()));
  MessageBoxAnswerer discard(QMessageBox::Discard, "unsaved_prompt");
  DoubleClickTake(*window_, kTakeB);
  ASSERT_TRUE(discard.answered());
  ASSERT_TRUE(WaitForTake(context(), kTakeB));
  EXPECT_FALSE(window_->isWindowModified());
  EXPECT_FALSE(fs::exists(journal()));
  EXPECT_EQ(Files(), before) << "after Discard every file of the take and the labels is as it was";
  EXPECT_FALSE(fs::exists(take_dir_ / "markers_original.c3d"));
}

TEST_F(Unsaved, SaveWritesTheEditsAndTheirHistoryThenOpensTheOtherTake) {
  const std::string markers_before = ReadText(take_dir_ / "markers.c3d");
  const std::string labels_before = ReadText(label_file_);
  int marker = 0, boundary = 0;
  ASSERT_NO_FATAL_FAILURE(MakeEdits(&marker, &boundary));
  const double old_s = io::ReadAnnotation(label_file_).FindTier("phones")->intervals[boundary].end_s;
  const double new_s = BoundaryInMemory(boundary);
  const std::string name = lab().marker_names[marker];
  {
    MessageBoxAnswerer save(QMessageBox::Save, "unsaved_prompt");
    DoubleClickTake(*window_, kTakeB);
    ASSERT_TRUE(save.answered());
  }
  ASSERT_TRUE(WaitForTake(context(), kTakeB)) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_FALSE(fs::exists(journal()));
  EXPECT_NE(ReadText(take_dir_ / "markers.c3d"), markers_before);
  EXPECT_EQ(ReadText(take_dir_ / "markers_original.c3d"), markers_before);
  const core::Take saved = io::ReadTake(take_dir_ / "markers.c3d");
  const int m = saved.FindMarker(name);
  for (int f = 100; f <= 140; ++f) EXPECT_FALSE(saved.IsPresent(f, m)) << f;
  EXPECT_TRUE(saved.IsPresent(99, m));
  EXPECT_TRUE(saved.IsPresent(141, m));
  EXPECT_EQ(io::ReadAnnotation(label_file_).FindTier("phones")->intervals[boundary].end_s, new_s);
  EXPECT_EQ(ReadText(session_ / "labels" / "studio_originals" / "session.TextGrid"), labels_before);

  const core::TakeInfo info = core::TakeInfo::Load(take_dir_ / "take.json");
  const core::HistoryEntry* edit = info.LastEntry(core::Stage::kStudioEdit);
  ASSERT_TRUE(edit);
  ASSERT_EQ(edit->details["edits"].size(), 1u);
  EXPECT_EQ(edit->details["edits"][0].get<std::string>(), "delete " + name + " 100–140");
  const core::HistoryEntry* labels = info.LastEntry(core::Stage::kStudioLabels);
  ASSERT_TRUE(labels);
  EXPECT_EQ(labels->details["file"], "labels/session.TextGrid");
  EXPECT_EQ(labels->details["backup"], "labels/studio_originals/session.TextGrid");
  ASSERT_EQ(labels->details["edits"].size(), 1u);
  const nlohmann::json& item = labels->details["edits"][0];
  EXPECT_EQ(item["op"], "boundary");
  EXPECT_EQ(item["tier"], "phones");
  EXPECT_EQ(item["interval"].get<int>(), boundary);
  EXPECT_EQ(item["old"].get<double>(), old_s);
  EXPECT_EQ(item["new"].get<double>(), new_s);
}

TEST_F(Unsaved, QuittingOrClosingTheWindowAsksAndCancelKeepsItOpen) {
  QApplication::setQuitOnLastWindowClosed(false);  // this process is the test, not the studio
  const auto before = Files();
  int marker = 0, boundary = 0;
  ASSERT_NO_FATAL_FAILURE(MakeEdits(&marker, &boundary));
  {
    MessageBoxAnswerer cancel(QMessageBox::Cancel, "unsaved_prompt_quit");
    EXPECT_EQ(window_->quit_action()->shortcut(), QKeySequence(QKeySequence::Quit));
    window_->quit_action()->trigger();  // File ▸ Quit, Ctrl+Q
    ASSERT_TRUE(cancel.answered());
    EXPECT_EQ(cancel.informative(), "Save them before closing the studio?");
    EXPECT_TRUE(window_->isVisible());
  }
  {
    MessageBoxAnswerer cancel(QMessageBox::Cancel);
    EXPECT_FALSE(window_->close());  // the window's close button
    EXPECT_TRUE(cancel.answered());
    EXPECT_TRUE(window_->isVisible());
  }
  {
    // An application quit (the session manager, a signal) closes the windows first. quit() acts
    // only inside exec(), so the studio's own event loop runs here until the prompt was answered.
    MessageBoxAnswerer cancel(QMessageBox::Cancel);
    QTimer::singleShot(0, qApp, &QApplication::quit);
    QTimer leave;
    QObject::connect(&leave, &QTimer::timeout, [&] {
      if (cancel.answered()) QApplication::exit(0);  // exit() does not ask: only for the test's way out
    });
    leave.start(10);
    QApplication::exec();
    EXPECT_TRUE(cancel.answered());
    EXPECT_TRUE(window_->isVisible());
  }
  EXPECT_EQ(context()->undo_stack()->index(), 2);
  EXPECT_TRUE(fs::exists(journal()));
  {
    MessageBoxAnswerer discard(QMessageBox::Discard);
    window_->quit_action()->trigger();
    EXPECT_TRUE(discard.answered());
    EXPECT_FALSE(window_->isVisible());
  }
  EXPECT_FALSE(fs::exists(journal()));
  EXPECT_EQ(Files(), before);
  QApplication::setQuitOnLastWindowClosed(true);
}

// Saved label edits go back on the undo stack when the take is reopened (below its clean point),
// so Undo reverts them and a save writes the file again; the aligner's bytes stay in the backup.
TEST_F(Unsaved, SavedLabelEditsAreUndoableAfterReopeningAndTheBackupHoldsTheAlignersFile) {
  const std::string aligner_bytes = ReadText(label_file_);
  const std::string markers_before = ReadText(take_dir_ / "markers.c3d");
  const int boundary = MiddleBoundary();
  ASSERT_GE(boundary, 0);
  const double old_s = BoundaryInMemory(boundary);
  window_->timeline()->MoveBoundary("phones", boundary, context()->labels()->ToTake(old_s) + 0.02);
  const double new_s = BoundaryInMemory(boundary);
  ASSERT_NE(new_s, old_s);
  bool ok = false;
  ASSERT_TRUE(WaitForJob(window_->cleaning()->Save(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_EQ(io::ReadAnnotation(label_file_).FindTier("phones")->intervals[boundary].end_s, new_s);
  EXPECT_EQ(ReadText(take_dir_ / "markers.c3d"), markers_before) << "a label-only save leaves the markers alone";
  EXPECT_FALSE(fs::exists(take_dir_ / "markers_original.c3d"));

  // Reopened (another take in between, so nothing is left in memory).
  DoubleClickTake(*window_, kTakeB);
  ASSERT_TRUE(WaitForTake(context(), kTakeB));
  EXPECT_EQ(context()->undo_stack()->count(), 0) << "take B has no saved label edits of its own";
  DoubleClickTake(*window_, kTakeA);
  ASSERT_TRUE(WaitForTake(context(), kTakeA));
  QUndoStack* stack = context()->undo_stack();
  ASSERT_EQ(stack->count(), 1);
  EXPECT_TRUE(stack->isClean());
  EXPECT_EQ(stack->undoText(), QString("move phones boundary after interval %1 (saved)").arg(boundary));
  EXPECT_EQ(BoundaryInMemory(boundary), new_s);

  context()->Undo();
  EXPECT_EQ(BoundaryInMemory(boundary), old_s);
  EXPECT_TRUE(window_->isWindowModified());
  ASSERT_TRUE(WaitForJob(window_->cleaning()->Save(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_EQ(io::ReadAnnotation(label_file_).FindTier("phones")->intervals[boundary].end_s, old_s);
  EXPECT_EQ(CanonicalLabels(io::ReadAnnotation(label_file_)), CanonicalLabels(io::ParseTextGrid(aligner_bytes, "aligner")));
  // The backup still holds the aligner's bytes (never overwritten) and is the only one.
  EXPECT_EQ(ReadText(session_ / "labels" / "studio_originals" / "session.TextGrid"), aligner_bytes);
  EXPECT_EQ(LabelBackups(label_file_).size(), 1u);
  const core::TakeInfo info = core::TakeInfo::Load(take_dir_ / "take.json");
  const auto entries = EntriesSinceRevert(info, core::Stage::kStudioLabels);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[1]->details["edits"].size(), 0u);
  EXPECT_EQ(entries[1]->details["edits_saved"].get<int>(), 1);
  // Reopened once more: nothing left to undo.
  context()->OpenTake(kTakeA);
  ASSERT_TRUE(WaitUntil([&] { return !context()->head_pending() && context()->take() && stack->count() == 0; }));
}

TEST_F(Unsaved, RevertToRecordedGivesBackTheRecordedTakeAndKeepsTheEditedFilesAside) {
  window_->ShowPanel("cleaning");
  auto* revert = window_->cleaning()->findChild<QPushButton*>("revert_take");
  ASSERT_TRUE(revert);
  const auto json_recorded = nlohmann::json::parse(ReadText(take_dir_ / "take.json"));
  const std::string markers_recorded = ReadText(take_dir_ / "markers.c3d");
  const std::string labels_recorded = ReadText(label_file_);
  const std::int64_t frames = lab().frame_count();

  // As recorded: refused, with the reason.
  TakeRecentErrors();
  QTest::mouseClick(revert, Qt::LeftButton);
  QStringList errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("is as it was recorded: nothing to revert")) << errors[0].toStdString();

  // A marker edit, a label edit and a trim, saved (the trim reopens the take), then one more
  // edit left unsaved.
  int marker = 0, boundary = 0;
  ASSERT_NO_FATAL_FAILURE(MakeEdits(&marker, &boundary));
  window_->cleaning()->SetRange(24, frames - 30);  // 60 Hz, 30 fps timecode: 24 frames = 12 timecode frames
  ASSERT_TRUE(window_->cleaning()->Trim()) << window_->cleaning()->last_result().toStdString();
  bool ok = false;
  ASSERT_TRUE(WaitForJob(window_->cleaning()->Save(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  // Reopened from the files: the trim and the delete are gone from the stack, the saved label
  // edit is back on it (below the clean point).
  ASSERT_TRUE(WaitUntil([&] {
    return context()->EditsBlocked().isEmpty() && !context()->head_pending() && context()->undo_stack()->count() == 1;
  }));
  ASSERT_EQ(lab().frame_count(), frames - 54);
  const std::string markers_edited = ReadText(take_dir_ / "markers.c3d");
  const std::string labels_edited = ReadText(label_file_);
  ASSERT_NE(markers_edited, markers_recorded);
  ASSERT_NE(labels_edited, labels_recorded);
  context()->SelectMarker(marker);
  window_->cleaning()->SetRange(10, 20);
  ASSERT_TRUE(window_->cleaning()->Delete());
  ASSERT_TRUE(fs::exists(journal()));

  {
    MessageBoxAnswerer confirm("revert", "revert_confirm");
    QTest::mouseClick(revert, Qt::LeftButton);
    ASSERT_TRUE(confirm.answered());
    EXPECT_EQ(confirm.text(), QString("Revert take %1 to what was recorded?").arg(kTakeA));
    for (const char* line : {"markers.c3d from markers_original.c3d", "1 trim undone", "1 label edit of this take taken back in labels/session.TextGrid",
                             "1 unsaved change will be discarded too", "studio_reverted/"})
      EXPECT_TRUE(confirm.informative().contains(line)) << line << " in " << confirm.informative().toStdString();
  }
  ASSERT_TRUE(WaitUntil([&] { return !context()->saving() && !context()->head_pending() && context()->take() && lab().frame_count() == frames; }))
      << TakeRecentErrors().join("; ").toStdString();
  EXPECT_EQ(ReadText(take_dir_ / "markers.c3d"), markers_recorded);
  EXPECT_EQ(ReadText(take_dir_ / "markers.c3d"), ReadText(take_dir_ / "markers_original.c3d"));
  EXPECT_EQ(ReadText(label_file_), labels_recorded);
  EXPECT_FALSE(fs::exists(journal()));
  EXPECT_FALSE(window_->isWindowModified());
  EXPECT_EQ(context()->undo_stack()->count(), 0) << "reverted label edits are not offered for undo";

  const auto json = nlohmann::json::parse(ReadText(take_dir_ / "take.json"));
  for (const char* key : {"frames", "first_frame", "capture_start_s", "timecode", "dropped_frames", "gaps"})
    EXPECT_EQ(json.value(key, nlohmann::json()), json_recorded.value(key, nlohmann::json())) << key;
  EXPECT_TRUE(json["studio"]["flags"].empty());
  const nlohmann::json& entry = json["history"].back();
  EXPECT_EQ(entry["stage"], "studio revert");
  EXPECT_EQ(entry["trims_undone"].get<int>(), 1);
  EXPECT_EQ(entry["label_edits_undone"].get<int>(), 1);
  const fs::path aside = session_ / entry["kept_aside"].get<std::string>();
  EXPECT_EQ(ReadText(aside / "markers.c3d"), markers_edited);
  EXPECT_EQ(ReadText(aside / "shared-session.TextGrid"), labels_edited);
  EXPECT_TRUE(fs::exists(aside / "take.json"));
  EXPECT_EQ(acq::Catalog::Open(session_).FindTake(kTakeA)->frames, frames);

  // Once prep has synced the take, revert is refused and nothing changes.
  context()->SelectMarker(marker);
  window_->cleaning()->SetRange(10, 20);
  ASSERT_TRUE(window_->cleaning()->Delete());
  ASSERT_TRUE(WaitForJob(window_->cleaning()->Save(), &ok));
  ASSERT_TRUE(ok);
  WriteText(take_dir_ / "audio.wav", "");  // what prep's sync cut leaves
  const auto files = Files();
  TakeRecentErrors();
  QTest::mouseClick(revert, Qt::LeftButton);
  errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("prep has already synced take")) << errors[0].toStdString();
  EXPECT_EQ(Files(), files);
}

}  // namespace
}  // namespace facecap::test

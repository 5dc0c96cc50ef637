// The small things of issue 19 that made the studio feel unfinished, each driven as a user meets
// it: Home/End, a window that stays on the screen with long status texts, the prompt list's cut
// entries, status texts that follow the action, the wheel over unfocused controls, the user's own
// Disconnect, `--help` without a display, `--screenshot` that fails, filled samples drawn orange,
// and the selected marker kept by name across takes whose marker orders differ.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>
#include <QApplication>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QProcess>
#include <QPushButton>
#include <QProcessEnvironment>
#include <QScreen>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTest>
#include <QUndoStack>
#include <QWheelEvent>

#include "acquisition/catalog/session_folder.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/cleaning_panel.h"
#include "viewer/error_report.h"
#include "viewer/frame_geometry.h"
#include "viewer/main_window.h"
#include "viewer/marker_scene.h"
#include "viewer/marker_view.h"
#include "viewer/recording_panel.h"
#include "viewer/recording_worker.h"
#include "viewer/session_browser.h"
#include "viewer/studio_context.h"
#include "viewer/takes_table_model.h"
#include "viewer/timeline_panel.h"
#include "viewer/timeline_tracks.h"
#include "viewer/training_panel.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

QString StudioBinary() { return QString::fromStdString((fs::path(FACECAP_BINARY_DIR) / "bin" / "facecap-studio").string()); }

// A copy of `take` with its markers in the reverse order (positions, flags, residuals, roles),
// shown as a synthesis is: another file's marker list.
TakeData Reversed(const TakeData& take) {
  TakeData out = take;
  out.id = take.id + "-reversed";
  out.synthetic = true;
  out.head.reset();
  out.head_pose = Eigen::MatrixXd::Constant(take.frames(), 12, std::numeric_limits<double>::quiet_NaN());
  const int n = take.lab.marker_count();
  std::reverse(out.lab.marker_names.begin(), out.lab.marker_names.end());
  if (!out.lab.marker_descriptions.empty()) std::reverse(out.lab.marker_descriptions.begin(), out.lab.marker_descriptions.end());
  std::reverse(out.roles.begin(), out.roles.end());
  std::reverse(out.layout_index.begin(), out.layout_index.end());
  for (int m = 0; m < n; ++m) {
    const int from = n - 1 - m;
    out.lab.positions.middleCols(3 * m, 3) = take.lab.positions.middleCols(3 * from, 3);
    out.lab.flags.col(m) = take.lab.flags.col(from);
    if (take.lab.residuals.cols() == n) out.lab.residuals.col(m) = take.lab.residuals.col(from);
    if (take.lab.camera_masks.cols() == n) out.lab.camera_masks.col(m) = take.lab.camera_masks.col(from);
  }
  return out;
}

// Opens another take of the session open in `context` and waits for it.
bool OpenAnother(StudioContext* context, const std::string& take_id) {
  QSignalSpy opened(context, &StudioContext::TakeOpened);
  context->OpenTake(take_id);
  return WaitUntil([&] { return opened.count() > 0; }) && context->take()->id == take_id;
}

class StudioPolish : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    session_ = SimulateSession(*dir_ / "session", 2, {Emotion::kNeutral, Emotion::kHappy}, 91);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static TempDir* dir_;
  static fs::path session_;
};
TempDir* StudioPolish::dir_ = nullptr;
fs::path StudioPolish::session_;

TEST_F(StudioPolish, HomeAndEndGoToTheFirstAndLastFrame) {
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session_, FirstTake(session_)));
  StudioContext* context = window->context();
  const std::int64_t last = context->take()->frames() - 1;
  ASSERT_GT(last, 10);
  context->SetFrame(last / 2);
  // Shortcuts work in the active window.
  window->activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(window.get()));
  window->marker_view()->setFocus();  // not a text box, which keeps Home/End for its cursor
  QTest::keyClick(window->marker_view(), Qt::Key_End);
  EXPECT_EQ(context->frame(), last);
  QTest::keyClick(window->marker_view(), Qt::Key_Home);
  EXPECT_EQ(context->frame(), 0);
  // The buttons whose tooltips promise the keys do the same.
  context->SetFrame(5);
  QTest::mouseClick(window->timeline()->findChild<QPushButton*>("last_frame"), Qt::LeftButton);
  EXPECT_EQ(context->frame(), last);
  QTest::mouseClick(window->timeline()->findChild<QPushButton*>("first_frame"), Qt::LeftButton);
  EXPECT_EQ(context->frame(), 0);
}

TEST_F(StudioPolish, WindowStaysWithinTheScreenWithTheLongestStatusTexts) {
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session_, FirstTake(session_)));
  const int screen_width = window->screen()->availableGeometry().width();
  ASSERT_GT(screen_width, 0);
  // What a take without labels or audio says (label_document.cpp), made longer than any screen.
  QString note = "no labels: looked for";
  for (int i = 0; i < 12; ++i) note += QString(" %1/labels/aligner-%2/s001-neutral-1.TextGrid").arg(QString::fromStdString(session_.string())).arg(i);
  note += "; audio not shown: " + QString::fromStdString((session_ / "audio" / "session-recording-that-is-not-there.wav").string());
  ASSERT_TRUE(window->context()->ShowTake(Reversed(*window->context()->take()), std::nullopt, std::nullopt, note));
  // Every panel's status line at its longest at the same time.
  for (const char* name : {"cleaning_result", "synth_status", "source_status"})
    if (auto* label = window->findChild<QLabel*>(name)) label->setText(note);
  for (const char* panel : {"browser", "cleaning", "recording", "prep", "training"}) {
    ASSERT_TRUE(window->ShowPanel(panel));
    QApplication::processEvents();
    EXPECT_LE(window->width(), screen_width) << panel;
    EXPECT_LE(window->minimumSizeHint().width(), screen_width) << panel;
    EXPECT_LE(window->minimumWidth(), screen_width) << panel;
  }
  EXPECT_EQ(window->width(), 1280);
  // The note is all there (in the label, wrapped, and its tooltip).
  auto* sources = window->timeline()->findChild<QLabel*>("timeline_sources");
  ASSERT_NE(sources, nullptr);
  EXPECT_TRUE(sources->text().contains(note));
  EXPECT_TRUE(sources->toolTip().contains(note));
  SaveWindowShot(*window, "studio_long_status");
}

TEST_F(StudioPolish, PromptListCutsByCharactersWithAnEllipsis) {
  // s002 of the shipped list is 41 characters: a cut at 40 bytes split "å" ("tulpaner i g�").
  const core::Prompt swedish{"s002", "Min syster köpte sju gula tulpaner i går."};
  const QString item = PromptItemText(swedish);
  EXPECT_EQ(QString::fromUtf8(item.toUtf8()), item);
  EXPECT_FALSE(item.contains(QChar::ReplacementCharacter));
  EXPECT_TRUE(item.endsWith(QStringLiteral("…"))) << item.toStdString();
  EXPECT_TRUE(item.startsWith("s002  Min syster köpte sju gula tulpaner i")) << item.toStdString();
  const QString shown = item.mid(6, item.size() - 7);
  EXPECT_TRUE(QString::fromStdString(swedish.text).startsWith(shown + " ")) << "cut at a word boundary: " << item.toStdString();
  EXPECT_LE(shown.size(), 40);
  // A short prompt is whole; a long word is cut inside, but never inside a surrogate pair.
  EXPECT_EQ(PromptItemText({"s003", "Kyrkan på torget."}), QString("s003  Kyrkan på torget."));
  const QString emoji = PromptItemText({"x", QString(39, 'a').toStdString() + "\U0001F600" + "tail"});
  EXPECT_FALSE(emoji.back().isHighSurrogate());
  EXPECT_FALSE(emoji.chopped(1).back().isHighSurrogate()) << "a lone high surrogate before the ellipsis";
  EXPECT_TRUE(emoji.endsWith(QStringLiteral("…")));

  // The recording panel's list: every entry valid, the long ones with an ellipsis and the whole
  // prompt in the tooltip.
  auto window = ShownWindow();
  ASSERT_TRUE(window->context()->OpenSession(session_));
  QComboBox* prompts = window->recording()->prompt_box();
  ASSERT_GT(prompts->count(), 1);
  int cut = 0;
  for (int i = 0; i < prompts->count(); ++i) {
    const QString text = prompts->itemText(i), whole = prompts->itemData(i, Qt::ToolTipRole).toString();
    EXPECT_FALSE(text.contains(QChar::ReplacementCharacter)) << text.toStdString();
    EXPECT_EQ(QString::fromUtf8(text.toUtf8()), text);
    if (whole.size() > 40) {
      ++cut;
      EXPECT_TRUE(text.endsWith(QStringLiteral("…"))) << text.toStdString();
    } else {
      EXPECT_TRUE(text.endsWith(whole)) << text.toStdString();
    }
  }
  EXPECT_GT(cut, 0);
}

TEST_F(StudioPolish, BrowserCountsTheTakesItShows) {
  auto window = ShownWindow();
  ASSERT_TRUE(window->context()->OpenSession(session_));
  SessionBrowser* browser = window->browser();
  const int all = browser->model()->rowCount();
  ASSERT_EQ(all, 4);
  EXPECT_EQ(browser->summary_label()->text(), QString("4 of 4 takes"));
  QTest::keyClicks(browser->filter_edit(), QString::fromStdString(FirstTake(session_)));
  QApplication::processEvents();
  const int shown = browser->proxy()->rowCount();
  ASSERT_EQ(shown, 1);
  EXPECT_EQ(browser->summary_label()->text(), QString("1 of 4 takes"));
  browser->filter_edit()->clear();
  EXPECT_EQ(browser->summary_label()->text(), QString("4 of 4 takes"));
}

TEST_F(StudioPolish, CleaningResultFollowsUndoAndRedo) {
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session_, FirstTake(session_)));
  window->ShowPanel("cleaning");
  StudioContext* context = window->context();
  CleaningPanel* cleaning = window->cleaning();
  auto* result = cleaning->findChild<QLabel*>("cleaning_result");
  ASSERT_NE(result, nullptr);
  const int source = context->take()->lab.FindMarker("LowerLipMid"), target = context->take()->lab.FindMarker("UpperLipMid");
  ASSERT_GE(source, 0);
  ASSERT_GE(target, 0);
  context->SelectMarker(source);
  cleaning->findChild<QSpinBox*>("range_first")->setValue(30);
  cleaning->findChild<QSpinBox*>("range_last")->setValue(59);
  ASSERT_TRUE(cleaning->Relabel(target, CleaningPanel::Overwrite::kOverwrite));
  const QString relabel = "relabel LowerLipMid as UpperLipMid 30–59";
  EXPECT_TRUE(result->text().startsWith(relabel)) << result->text().toStdString();
  context->undo_stack()->undo();
  EXPECT_EQ(result->text(), "undone: " + relabel);
  EXPECT_EQ(cleaning->last_result(), result->text());
  context->undo_stack()->redo();
  EXPECT_EQ(result->text(), "redone: " + relabel);
  // A new edit after an undo is described by its own message, not as a redo.
  context->undo_stack()->undo();
  ASSERT_TRUE(cleaning->Delete());
  EXPECT_EQ(result->text(), QString("delete LowerLipMid 30–59"));
  // Another take (nothing left unsaved, so no prompt): the old take's message goes.
  while (context->undo_stack()->canUndo()) context->undo_stack()->undo();
  ASSERT_NE(FirstTake(session_), "s001-neutral-1");
  ASSERT_TRUE(OpenAnother(context, "s001-neutral-1"));
  EXPECT_TRUE(result->text().isEmpty()) << result->text().toStdString();
  TakeRecentErrors();
}

TEST_F(StudioPolish, SynthesisNoteFollowsTheModelsWritten) {
  TempDir dir;
  fs::copy(session_, dir / "session", fs::copy_options::recursive);
  auto window = ShownWindow();
  ASSERT_TRUE(window->context()->OpenSession(dir / "session"));
  TrainingPanel* training = window->training();
  auto* note = training->findChild<QLabel*>("synth_status");
  ASSERT_NE(note, nullptr);
  EXPECT_TRUE(note->text().startsWith("no models in")) << note->text().toStdString();
  // What a finished training does: models written into models_dir(), then the list re-read.
  fs::create_directories(training->models_dir());
  std::ofstream(training->models_dir() / "neutral.json") << "{}";
  training->ReloadModels();
  EXPECT_FALSE(note->text().contains("train first")) << note->text().toStdString();
  EXPECT_TRUE(note->text().startsWith("1 model in")) << note->text().toStdString();
  EXPECT_EQ(training->synth_emotion_box()->count(), 1);
}

// A wheel turn as the window system delivers it, over the middle of `widget`.
void Wheel(QWidget* widget, int delta) {
  const QPointF local(widget->width() / 2.0, widget->height() / 2.0);
  QWheelEvent event(local, widget->mapToGlobal(local), QPoint(), QPoint(0, delta), Qt::NoButton, Qt::NoModifier,
                    Qt::NoScrollPhase, false);
  QApplication::sendEvent(widget, &event);
}

TEST_F(StudioPolish, WheelChangesOnlyFocusedControls) {
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session_, FirstTake(session_)));
  window->ShowPanel("cleaning");
  window->activateWindow();
  ASSERT_TRUE(QTest::qWaitForWindowActive(window.get()));
  auto* combo = window->cleaning()->findChild<QComboBox*>("relabel_to");
  auto* spin = window->cleaning()->findChild<QSpinBox*>("range_first");
  ASSERT_NE(combo, nullptr);
  ASSERT_NE(spin, nullptr);
  ASSERT_GT(combo->count(), 3);
  combo->setCurrentIndex(1);
  spin->setValue(10);
  window->marker_view()->setFocus();
  QApplication::processEvents();
  ASSERT_FALSE(combo->hasFocus());
  EXPECT_EQ(combo->focusPolicy(), Qt::StrongFocus);
  Wheel(combo, -120);
  Wheel(spin, 120);
  EXPECT_EQ(combo->currentIndex(), 1);
  EXPECT_EQ(spin->value(), 10);
  EXPECT_FALSE(combo->hasFocus()) << "the wheel must not hand the focus over";
  // Focused (a click or Tab), the wheel works as before.
  combo->setFocus();
  ASSERT_TRUE(combo->hasFocus());
  Wheel(combo, -120);
  EXPECT_EQ(combo->currentIndex(), 2);
  spin->setFocus();
  Wheel(spin, 120);
  EXPECT_EQ(spin->value(), 11);
}

TEST_F(StudioPolish, OwnDisconnectIsNotShownAsAnError) {
  TempDir dir;
  auto window = ShownWindow();
  const fs::path target = dir / "new-session";
  ASSERT_TRUE(window->context()->CreateSession(target, acq::DefaultSessionInfo(target))) << TakeRecentErrors().join("; ").toStdString();
  window->ShowPanel("recording");
  RecordingPanel* panel = window->recording();
  panel->url_box()->setEditText(QString::fromStdString("replay://" + (session_ / "takes" / FirstTake(session_) / "markers.c3d").string()));
  QSignalSpy streaming(panel->worker(), &RecordingWorker::Streaming);
  ASSERT_TRUE(panel->ConnectSource());
  ASSERT_TRUE(WaitUntil([&] { return streaming.count() > 0; }, 15000)) << TakeRecentErrors().join("; ").toStdString();
  QLabel* status = panel->status_label();
  const QString error_colour = "#d04040";
  QTest::mouseClick(panel->findChild<QPushButton*>("connect_source"), Qt::LeftButton);
  ASSERT_TRUE(WaitUntil([&] { return status->text().startsWith("disconnected"); }, 5000)) << status->text().toStdString();
  QApplication::processEvents();
  EXPECT_FALSE(status->styleSheet().contains(error_colour)) << status->styleSheet().toStdString();
  EXPECT_NE(status->palette().color(QPalette::WindowText), QColor(error_colour));
}

TEST(StudioPolishCommandLine, HelpWithoutADisplayPrintsHelpAndExitsZero) {
  QProcess process;
  QProcessEnvironment environment = QProcessEnvironment::systemEnvironment();
  for (const char* name : {"DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM", "XAUTHORITY"}) environment.remove(name);
  process.setProcessEnvironment(environment);
  process.start(StudioBinary(), {"--help"});
  ASSERT_TRUE(process.waitForFinished(30000));
  const QString out = QString::fromUtf8(process.readAllStandardOutput());
  EXPECT_EQ(process.exitStatus(), QProcess::NormalExit) << process.readAllStandardError().toStdString();
  EXPECT_EQ(process.exitCode(), 0);
  EXPECT_TRUE(out.contains("Usage:")) << out.toStdString();
  EXPECT_TRUE(out.contains("--screenshot")) << out.toStdString();
  process.start(StudioBinary(), {"--version"});
  ASSERT_TRUE(process.waitForFinished(30000));
  EXPECT_EQ(process.exitCode(), 0);
  EXPECT_TRUE(process.readAllStandardOutput().startsWith("facecap-studio "));
}

TEST_F(StudioPolish, FailedScreenshotWritesNoFile) {
  const fs::path png = dir_->path() / "unknown-marker.png";
  QProcess process;
  process.start(StudioBinary(), {QString::fromStdString(session_.string()), "--take", QString::fromStdString(FirstTake(session_)),
                                 "--marker", "NoSuchMarker", "--size", "800x600", "--screenshot", QString::fromStdString(png.string())});
  ASSERT_TRUE(process.waitForFinished(60000));
  EXPECT_EQ(process.exitCode(), 1);
  EXPECT_TRUE(process.readAllStandardError().contains("NoSuchMarker"));
  EXPECT_FALSE(fs::exists(png));
}

TEST_F(StudioPolish, FilledSamplesAreDrawnInTheFilledColour) {
  // A gap fill flags kFilled | kEdited; the 3D view and the timeline's strip draw it orange.
  const std::array<unsigned char, 3> orange{255, 150, 30}, magenta{230, 70, 230};
  EXPECT_EQ(StateColor(StateOf(core::kFilled | core::kEdited, true), false), orange);
  EXPECT_EQ(StateColor(StateOf(core::kEdited, true), false), magenta);
  EXPECT_EQ(StripColor(MarkerState::kFilled).rgb(), QColor(255, 150, 30).rgb());
  EXPECT_EQ(StripColor(MarkerState::kEdited).rgb(), QColor(230, 70, 230).rgb());
  core::Take take({"A"}, 10, 100.0);
  for (int f = 0; f < 10; ++f) take.positions.row(f).setZero();
  for (int f = 2; f < 5; ++f) take.flags(f, 0) = core::kFilled | core::kEdited;
  for (int f = 7; f < 9; ++f) take.flags(f, 0) = core::kEdited;
  EXPECT_EQ(StateRuns(take, 0, MarkerState::kFilled), (std::vector<SampleRun>{{0, 2, 3}}));
  EXPECT_EQ(StateRuns(take, 0, MarkerState::kEdited), (std::vector<SampleRun>{{0, 7, 2}}));
}

TEST_F(StudioPolish, SelectedMarkerIsKeptByNameAcrossTakes) {
  auto window = ShownWindow();
  const std::string take_id = FirstTake(session_);
  ASSERT_TRUE(OpenSessionAndTake(*window, session_, take_id));
  StudioContext* context = window->context();
  const int n = context->take()->lab.marker_count();
  const int lip = context->take()->lab.FindMarker("LowerLipMid");
  ASSERT_GE(lip, 0);
  ASSERT_NE(lip, n - 1 - lip);
  context->SelectMarker(lip);
  ASSERT_EQ(context->selected_marker(), lip);
  QSignalSpy selected(context, &StudioContext::MarkerSelected);
  // A synthesis (or another file) with the markers in another order.
  ASSERT_TRUE(context->ShowTake(Reversed(*context->take())));
  EXPECT_EQ(context->selected_marker(), n - 1 - lip);
  EXPECT_EQ(context->take()->lab.marker_names[context->selected_marker()], "LowerLipMid");
  ASSERT_GE(selected.count(), 1);
  EXPECT_EQ(selected.back()[0].toInt(), n - 1 - lip);
  // Back to a take of the session: its own row of that name.
  ASSERT_NE(take_id, "s001-neutral-1");
  ASSERT_TRUE(OpenAnother(context, "s001-neutral-1"));
  ASSERT_GE(context->selected_marker(), 0);
  EXPECT_EQ(context->take()->lab.marker_names[context->selected_marker()], "LowerLipMid");
  // A take without that marker selects none, and the name is kept for the next one.
  TakeData without = *context->take();
  without.lab = core::Take({"Other"}, context->take()->frames(), context->take()->rate_hz());
  without.lab.positions.setZero();
  without.roles.assign(1, core::MarkerRole::kOther);
  without.layout_index.assign(1, -1);
  without.head.reset();
  without.head_pose = Eigen::MatrixXd::Constant(without.lab.frame_count(), 12, std::numeric_limits<double>::quiet_NaN());
  without.synthetic = true;
  ASSERT_TRUE(context->ShowTake(std::move(without)));
  EXPECT_EQ(context->selected_marker(), -1);
  ASSERT_TRUE(OpenAnother(context, take_id));
  ASSERT_GE(context->selected_marker(), 0);
  EXPECT_EQ(context->selected_marker(), lip);
  TakeRecentErrors();
}

}  // namespace
}  // namespace facecap::test

// The real studio window driven with QTest under xvfb: the 3D view draws markers (pixel counts on
// the grabbed window), a synthetic click on a marker's projection selects it everywhere, playback
// and scrubbing move the frame at the take's rate, dragging a phone boundary and editing a label
// change the labels (undo restores them, saving writes the file), accept/reject and notes reach the catalog, bad
// input is reported without touching the session, and `facecap-studio --screenshot` works.
#include <filesystem>

#include <gtest/gtest.h>
#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QDateEdit>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QMouseEvent>
#include <QPlainTextEdit>
#include <QProcess>
#include <QPushButton>
#include <QSignalSpy>
#include <QSlider>
#include <QTableView>
#include <QTest>
#include <QUndoStack>
#include <nlohmann/json.hpp>

#include "acquisition/catalog/catalog.h"
#include "core/session.h"
#include "core/io/registry.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/cleaning_panel.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/marker_scene.h"
#include "viewer/marker_view.h"
#include "viewer/playback_clock.h"
#include "viewer/recording_panel.h"
#include "viewer/session_browser.h"
#include "viewer/session_details_dialog.h"
#include "viewer/studio_context.h"
#include "viewer/takes_table_model.h"
#include "viewer/timeline_panel.h"
#include "viewer/timeline_tracks.h"
#include "viewer/vtk_gl_widget.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

const fs::path& Pristine() {
  static TempDir dir;
  static const fs::path session = SimulateSession(dir / "session", 2, {Emotion::kNeutral, Emotion::kHappy});
  return session;
}

class StudioTest : public testing::Test {
 protected:
  void SetUp() override {
    fs::copy(Pristine(), dir_ / "session", fs::copy_options::recursive);
    session_ = dir_ / "session";
    window_ = std::make_unique<MainWindow>();
    window_->resize(1280, 800);
    window_->show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(window_.get()));
    TakeRecentErrors();
  }
  void TearDown() override { window_.reset(); }
  StudioContext* context() { return window_->context(); }
  VtkGlWidget* gl() { return window_->marker_view()->gl_widget(); }
  QRect GlRect() { return QRect(gl()->mapTo(window_.get(), QPoint(0, 0)), gl()->size()); }
  int MeasuredPixels(const QImage& image) {
    const QRect r = GlRect();
    const auto c = StateColor(MarkerState::kMeasured, false);
    return CountPixelsNear(image, c[0], c[1], c[2], 40, r.x(), r.y(), r.width(), r.height());
  }

  TempDir dir_;
  fs::path session_;
  std::unique_ptr<MainWindow> window_;
};

TEST_F(StudioTest, ThreeDViewDrawsMarkers) {
  ASSERT_TRUE(OpenSessionAndTake(*window_, session_, "s001-happy-1"));
  context()->SetFrame(60);
  SceneOptions options = window_->marker_view()->options();
  options.axes = false;  // the head frame's green y axis must not count as marker pixels
  window_->marker_view()->SetOptions(options);
  const QImage shown = SaveWindowShot(*window_, "studio_markers");
  const int present = static_cast<int>(std::count_if(window_->marker_view()->frame_points().states.begin(),
                                                    window_->marker_view()->frame_points().states.end(),
                                                    [](MarkerState s) { return s != MarkerState::kMissing; }));
  const int with_markers = MeasuredPixels(shown);
  options.markers = false;
  window_->marker_view()->SetOptions(options);
  const QImage hidden = SaveWindowShot(*window_, "studio_markers_hidden");
  const int without_markers = MeasuredPixels(hidden);
  std::printf("3D view: %d markers present, %d marker-coloured pixels drawn, %d with markers hidden\n", present,
              with_markers, without_markers);
  EXPECT_GE(present, 25);
  // 25 facial spheres of 2.5 mm radius on a face filling the view: well over 20 px each.
  EXPECT_GT(with_markers, 20 * 25);
  EXPECT_LT(without_markers, with_markers / 20);
  // Reference markers (cubes, their own colour) are drawn too.
  const auto ref = StateColor(MarkerState::kMeasured, true);
  const QRect r = GlRect();
  for (const char* name : {"LeftEar", "ForeheadLeft", "NoseTip"}) {
    options.markers = true;
    window_->marker_view()->SetOptions(options);
    const auto p = window_->marker_view()->ProjectMarker(context()->take()->lab.FindMarker(name));
    ASSERT_TRUE(p);
    const QRgb pixel = shown.pixel(r.topLeft() + p->toPoint());
    std::printf("%s at (%.0f, %.0f): rgb %d %d %d\n", name, p->x(), p->y(), qRed(pixel), qGreen(pixel), qBlue(pixel));
  }
  // (Lit faces of the cubes are lighter than their base colour, so a wider tolerance.)
  EXPECT_GT(CountPixelsNear(shown, ref[0], ref[1], ref[2], 60, r.x(), r.y(), r.width(), r.height()), 4 * 20);
  // Not blank: the view has a gradient background and a surface, so many distinct colours.
  QSet<QRgb> colours;
  for (int y = r.top(); y < r.bottom(); y += 4)
    for (int x = r.left(); x < r.right(); x += 4) colours.insert(shown.pixel(x, y));
  EXPECT_GT(colours.size(), 50);
  EXPECT_GT(window_->marker_view()->triangle_count(), 20);
}

TEST_F(StudioTest, ClickingAMarkerSelectsItEverywhere) {
  ASSERT_TRUE(OpenSessionAndTake(*window_, session_, "s001-neutral-1"));
  context()->SetFrame(30);
  QTest::qWait(50);
  const TakeData* take = context()->take();
  int picked = 0;
  for (const char* name : {"NoseTip", "Chin", "BrowOuterLeft", "LeftEar"}) {
    const int m = take->lab.FindMarker(name);
    const auto position = window_->marker_view()->ProjectMarker(m);
    ASSERT_TRUE(position) << name;
    ASSERT_TRUE(gl()->rect().contains(position->toPoint())) << name << " is off screen";
    QSignalSpy selected(context(), &StudioContext::MarkerSelected);
    QTest::mouseClick(gl(), Qt::LeftButton, Qt::NoModifier, position->toPoint());
    ASSERT_EQ(selected.count(), 1) << name;
    EXPECT_EQ(context()->selected_marker(), m) << name;
    EXPECT_EQ(window_->cleaning()->findChild<QLabel*>("cleaning_marker")->text().toStdString(), name);
    ++picked;
  }
  EXPECT_EQ(picked, 4);
  SaveWindowShot(*window_, "studio_picked");
  // A click on empty background keeps the selection.
  QTest::mouseClick(gl(), Qt::LeftButton, Qt::NoModifier, QPoint(5, gl()->height() - 5));
  EXPECT_EQ(context()->selected_marker(), take->lab.FindMarker("LeftEar"));
  // Dragging orbits the camera: the same marker projects elsewhere afterwards.
  const int nose = take->lab.FindMarker("NoseTip");
  const QPointF before = *window_->marker_view()->ProjectMarker(nose);
  const QPoint start = gl()->rect().center();
  QTest::mousePress(gl(), Qt::LeftButton, Qt::NoModifier, start);
  for (int k = 1; k <= 10; ++k) {
    QMouseEvent move(QEvent::MouseMove, QPointF(start + QPoint(8 * k, 0)), gl()->mapToGlobal(QPointF(start + QPoint(8 * k, 0))),
                     Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
    QApplication::sendEvent(gl(), &move);
  }
  QTest::mouseRelease(gl(), Qt::LeftButton, Qt::NoModifier, start + QPoint(80, 0));
  QTest::qWait(50);
  const QPointF after = *window_->marker_view()->ProjectMarker(nose);
  EXPECT_GT(std::hypot(after.x() - before.x(), after.y() - before.y()), 5.0);
}

TEST_F(StudioTest, PlaysAtTheTakeRateAndScrubs) {
  ASSERT_TRUE(OpenSessionAndTake(*window_, session_, "s001-neutral-1"));
  TimelinePanel* timeline = window_->timeline();
  const TakeData* take = context()->take();
  ASSERT_NEAR(take->rate_hz(), 60.0, 1e-9);
  // Frame update cost on this display (software GL under xvfb is far slower than a GPU).
  QElapsedTimer clock;
  clock.start();
  for (int i = 0; i < 30; ++i) {
    context()->SetFrame(i);
    QApplication::processEvents();
  }
  std::printf("frame update incl. painting: %.1f ms/frame\n", clock.nsecsElapsed() / 30e6);
  context()->SetFrame(0);
  // Every frame shown while playing is the frame due at that moment of the wall clock (frames are
  // skipped, never delayed, when painting is slow).
  for (double speed : {1.0, 2.0, 0.5}) {
    std::vector<std::pair<double, std::int64_t>> shown;  // (ms since play, frame)
    const std::int64_t start = context()->frame();
    auto connection = QObject::connect(context(), &StudioContext::FrameChanged, [&](std::int64_t f) {
      shown.emplace_back(clock.nsecsElapsed() / 1e6, f);
    });
    timeline->SetSpeed(speed);
    clock.restart();
    timeline->Play();
    QTest::qWait(600);
    timeline->Pause();
    QObject::disconnect(connection);
    ASSERT_GE(shown.size(), 5u) << "speed " << speed;
    double worst = 0;
    for (std::size_t i = 0; i < shown.size(); ++i) {
      const double due = start + shown[i].first / 1000.0 * 60.0 * speed;
      worst = std::max(worst, std::abs(static_cast<double>(shown[i].second) - due));
      if (i > 0) {
        EXPECT_GT(shown[i].second, shown[i - 1].second);
      }
    }
    const double span_s = (shown.back().first - shown.front().first) / 1000.0;
    const double rate = (shown.back().second - shown.front().second) / span_s;
    std::printf("speed %.1f: %zu frames shown, take frames advance at %.1f/s (due %.1f/s), worst offset %.2f frames\n",
                speed, shown.size(), rate, 60.0 * speed, worst);
    // One frame for the frame boundary plus 25 ms of wall clock for a late timer tick (this VM
    // pauses its vCPUs now and then); a clock that delays frames instead of skipping them falls
    // further behind with every slow paint and fails this and the rate check.
    EXPECT_LE(worst, 1.0 + 0.025 * 60.0 * speed) << "speed " << speed;
    EXPECT_NEAR(rate, 60.0 * speed, 0.15 * 60.0 * speed) << "speed " << speed;
    const std::int64_t paused_at = context()->frame();
    QTest::qWait(100);
    EXPECT_EQ(context()->frame(), paused_at);
  }
  // Scrub: slider, step buttons, a click on the ruler.
  timeline->slider()->setValue(100);
  EXPECT_EQ(context()->frame(), 100);
  QTest::mouseClick(timeline->findChild<QPushButton*>("step_forward"), Qt::LeftButton);
  EXPECT_EQ(context()->frame(), 101);
  QTest::mouseClick(timeline->findChild<QPushButton*>("step_back"), Qt::LeftButton);
  QTest::mouseClick(timeline->findChild<QPushButton*>("step_back"), Qt::LeftButton);
  EXPECT_EQ(context()->frame(), 99);
  TimelineTracks* tracks = timeline->tracks();
  const int x = static_cast<int>(std::lround(tracks->TimeToX(2.0)));
  QTest::mouseClick(tracks, Qt::LeftButton, Qt::NoModifier, QPoint(x, tracks->RowCentre("ruler")));
  EXPECT_NEAR(static_cast<double>(context()->frame()), 120.0, 1.0);
  // Playing to the end stops on the last frame.
  context()->SetFrame(take->frames() - 20);
  timeline->SetSpeed(4.0);
  timeline->Play();
  ASSERT_TRUE(WaitUntil([&] { return !timeline->clock()->playing(); }, 5000));
  EXPECT_EQ(context()->frame(), take->frames() - 1);
}

// Label edits are unsaved changes like marker edits: the drag moves the boundary in memory (the
// file is untouched), undo/redo move it back and forth, and Save writes the file (after keeping
// the aligner's bytes in labels/studio_originals/).
TEST_F(StudioTest, DraggingAPhoneBoundaryMovesItAndSavingWritesTheLabelFile) {
  ASSERT_TRUE(OpenSessionAndTake(*window_, session_, "s001-happy-1"));
  TimelineTracks* tracks = window_->timeline()->tracks();
  const TakeLabels* labels = context()->labels();
  ASSERT_TRUE(labels);
  const fs::path file = labels->source().path;
  EXPECT_EQ(file, session_ / "labels" / "session.TextGrid");
  const auto tiers = labels->Tiers();
  const auto phones = std::find_if(tiers.begin(), tiers.end(), [](const auto& t) { return t.name == "phones"; });
  ASSERT_NE(phones, tiers.end());
  // A labelled phone in the middle of the take with a wide right neighbour.
  int k = static_cast<int>(phones->intervals.size()) / 2;
  while (k + 1 < static_cast<int>(phones->intervals.size()) &&
         (phones->intervals[k].label.empty() || phones->intervals[k + 1].end_s - phones->intervals[k + 1].start_s < 0.05))
    ++k;
  ASSERT_LT(k + 1, static_cast<int>(phones->intervals.size()));
  const int index = phones->intervals[k].index;
  const double boundary = phones->intervals[k].end_s;
  const double file_before = io::ReadAnnotation(file).FindTier("phones")->intervals[index].end_s;
  const std::string bytes_before = ReadText(file);

  const int y = tracks->RowCentre("phones");
  ASSERT_GT(y, 0);
  const QPoint from(static_cast<int>(std::lround(tracks->TimeToX(boundary))), y);
  const double dt_target = 0.02;
  const int dx = static_cast<int>(std::lround(tracks->TimeToX(boundary + dt_target) - tracks->TimeToX(boundary)));
  ASSERT_GE(dx, 2);
  const QPoint to = from + QPoint(dx, 0);
  QTest::mousePress(tracks, Qt::LeftButton, Qt::NoModifier, from);
  QMouseEvent move(QEvent::MouseMove, QPointF(to), tracks->mapToGlobal(QPointF(to)), Qt::NoButton, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(tracks, &move);
  QTest::mouseRelease(tracks, Qt::LeftButton, Qt::NoModifier, to);

  const double moved_take_s = tracks->XToTime(to.x()) - boundary;
  const core::Annotation after = labels->annotation();
  const double file_after = after.FindTier("phones")->intervals[index].end_s;
  EXPECT_EQ(ReadText(file), bytes_before) << "an unsaved label edit must not touch the label file";
  EXPECT_TRUE(window_->isWindowModified());
  std::printf("boundary dragged %d px: %.4f s in take time, %.6f s in the label file\n", dx, moved_take_s,
              file_after - file_before);
  EXPECT_NEAR(file_after - file_before, moved_take_s * labels->source().scale, 1e-5);
  EXPECT_NEAR(file_after - file_before, dt_target, 0.5 * (tracks->XToTime(1) - tracks->XToTime(0)) + 1e-3);
  EXPECT_NEAR(after.FindTier("phones")->intervals[index + 1].start_s, file_after, 1e-9);
  SaveWindowShot(*window_, "studio_boundary_dragged");

  const auto in_memory = [&] { return labels->annotation().FindTier("phones")->intervals[index].end_s; };
  context()->undo_stack()->undo();
  EXPECT_EQ(in_memory(), file_before);
  EXPECT_FALSE(window_->isWindowModified());
  context()->undo_stack()->redo();
  EXPECT_EQ(in_memory(), file_after);
  bool ok = false;
  ASSERT_TRUE(WaitForJob(window_->cleaning()->Save(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_NEAR(io::ReadAnnotation(file).FindTier("phones")->intervals[index].end_s, file_after, 1e-9);
  EXPECT_EQ(ReadText(session_ / "labels" / "studio_originals" / "session.TextGrid"), bytes_before);
  EXPECT_FALSE(window_->isWindowModified());
  context()->undo_stack()->undo();  // below the saved state: modified again, the file as saved
  EXPECT_TRUE(window_->isWindowModified());
  EXPECT_EQ(in_memory(), file_before);

  // Double-click a word and type a new label.
  const auto words = std::find_if(tiers.begin(), tiers.end(), [](const auto& t) { return t.name == "words"; });
  const auto word = std::find_if(words->intervals.begin(), words->intervals.end(), [](const auto& i) { return !i.label.empty(); });
  ASSERT_NE(word, words->intervals.end());
  const QPoint at(static_cast<int>(tracks->TimeToX(0.5 * (word->start_s + word->end_s))), tracks->RowCentre("words"));
  QTest::mouseDClick(tracks, Qt::LeftButton, Qt::NoModifier, at);
  auto* editor = tracks->findChild<QLineEdit*>("label_editor");
  ASSERT_TRUE(editor && editor->isVisible());
  editor->setText("barnen");
  QTest::keyClick(editor, Qt::Key_Return);
  EXPECT_EQ(labels->annotation().FindTier("words")->intervals[word->index].label, "barnen");
  ASSERT_TRUE(WaitForJob(window_->cleaning()->Save(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const core::Annotation saved = io::ReadAnnotation(file);
  EXPECT_EQ(saved.FindTier("words")->intervals[word->index].label, "barnen");
  EXPECT_NEAR(saved.FindTier("phones")->intervals[index].end_s, file_before, 1e-9);
}

TEST_F(StudioTest, RejectAcceptAndNotesGoToTheCatalog) {
  ASSERT_TRUE(context()->OpenSession(session_));
  SessionBrowser* browser = window_->browser();
  EXPECT_EQ(browser->model()->rowCount(), 4);
  ASSERT_TRUE(browser->SelectTake("s002-neutral-1"));
  QTest::mouseClick(browser->findChild<QPushButton*>("reject_take"), Qt::LeftButton);
  EXPECT_EQ(acq::Catalog::Open(session_).FindTake("s002-neutral-1")->status, "rejected");
  EXPECT_EQ(acq::Catalog::Open(session_).FindTake("s001-neutral-1")->status, "recorded");
  // Filter by status and by text.
  browser->proxy()->SetStatus("rejected");
  EXPECT_EQ(browser->proxy()->rowCount(), 1);
  browser->proxy()->SetStatus("");
  QTest::keyClicks(browser->filter_edit(), "happy");
  EXPECT_EQ(browser->proxy()->rowCount(), 2);
  browser->filter_edit()->clear();
  // Sorting by duration, longest first.
  browser->table()->sortByColumn(TakesTableModel::kDuration, Qt::DescendingOrder);
  double longest = 0;
  for (const auto& row : acq::Catalog::Open(session_).Takes()) longest = std::max(longest, row.duration_s);
  const QModelIndex top = browser->proxy()->index(0, TakesTableModel::kDuration);
  EXPECT_NEAR(browser->proxy()->data(top, TakesTableModel::kSortRole).toDouble(), longest, 1e-9);
  // Accept returns the take to the status its history supports.
  ASSERT_TRUE(browser->SelectTake("s002-neutral-1"));
  QTest::mouseClick(browser->findChild<QPushButton*>("accept_take"), Qt::LeftButton);
  EXPECT_EQ(acq::Catalog::Open(session_).FindTake("s002-neutral-1")->status, "recorded");
  // Notes edited in the table.
  const int row = browser->model()->FindRow("s001-happy-1");
  browser->model()->setData(browser->model()->index(row, TakesTableModel::kNotes), "lip smack at 1.2 s", Qt::EditRole);
  EXPECT_EQ(acq::Catalog::Open(session_).FindTake("s001-happy-1")->notes, "lip smack at 1.2 s");
  EXPECT_EQ(browser->model()->row(row).notes, "lip smack at 1.2 s");
  EXPECT_TRUE(TakeRecentErrors().isEmpty());
}

TEST_F(StudioTest, SessionDetailsAreEditedInPlaceAndRecordedEmotionsStay) {
  // File ▸ Session details… is there, and usable once a session is open.
  QAction* menu_entry = nullptr;
  for (QAction* action : window_->menuBar()->findChildren<QAction*>())
    if (action->text() == "Session &details…") menu_entry = action;
  ASSERT_TRUE(menu_entry);
  EXPECT_FALSE(menu_entry->isEnabled());
  ASSERT_TRUE(OpenSessionAndTake(*window_, session_, "s001-happy-1"));
  EXPECT_TRUE(menu_entry->isEnabled());
  const core::SessionInfo before = core::SessionInfo::Load(session_ / "session.json");
  SessionDetailsDialog dialog(context(), window_.get());
  // Filled from session.json; neutral and happy have takes, so they stay (disabled, checked).
  EXPECT_EQ(dialog.name_edit()->text().toStdString(), before.name);
  for (Emotion e : {Emotion::kNeutral, Emotion::kHappy}) {
    EXPECT_TRUE(dialog.emotion_box(e)->isChecked()) << core::ToString(e);
    EXPECT_FALSE(dialog.emotion_box(e)->isEnabled()) << core::ToString(e);
  }
  EXPECT_TRUE(dialog.emotion_box(Emotion::kSad)->isEnabled());
  // An empty name is refused in the dialog, which stays open; nothing is written.
  dialog.name_edit()->setText("  ");
  dialog.accept();
  EXPECT_NE(dialog.result(), QDialog::Accepted);
  EXPECT_NE(dialog.error_text().indexOf("session name"), -1) << dialog.error_text().toStdString();
  EXPECT_EQ(core::SessionInfo::Load(session_ / "session.json").name, before.name);

  dialog.name_edit()->setText("Day 2, afternoon");
  dialog.actor_edit()->setText("actor07");
  dialog.date_edit()->setDate(QDate(2026, 12, 1));
  dialog.tracker_edit()->setText("Qualisys QTM 2023.1");
  dialog.notes_edit()->setPlainText("LowerLipMid re-glued before s002");
  dialog.emotion_box(Emotion::kSad)->setChecked(true);
  QSignalSpy changed(context(), &StudioContext::SessionDetailsChanged);
  dialog.accept();
  ASSERT_EQ(dialog.result(), QDialog::Accepted) << dialog.error_text().toStdString();
  EXPECT_EQ(changed.count(), 1);
  const core::SessionInfo after = core::SessionInfo::Load(session_ / "session.json");
  EXPECT_EQ(after.name, "Day 2, afternoon");
  EXPECT_EQ(after.actor, "actor07");
  EXPECT_EQ(after.date, "2026-12-01");
  EXPECT_EQ(after.tracker, "Qualisys QTM 2023.1");
  EXPECT_EQ(after.notes, "LowerLipMid re-glued before s002");
  EXPECT_EQ(after.emotions, (std::vector<std::string>{"neutral", "happy", "sad"}));
  EXPECT_EQ(after.marker_layout, before.marker_layout);
  EXPECT_EQ(after.prompts, before.prompts);
  // The open take stays open; the studio's copy and the recording panel follow the file.
  ASSERT_TRUE(context()->take());
  EXPECT_EQ(context()->take()->id, "s001-happy-1");
  EXPECT_EQ(context()->session()->context().info.actor, "actor07");
  auto* emotions = window_->recording()->findChild<QComboBox*>("emotion");
  ASSERT_TRUE(emotions);
  EXPECT_EQ(emotions->count(), 3);
  EXPECT_EQ(emotions->itemText(2), "sad");
  EXPECT_TRUE(TakeRecentErrors().isEmpty());
}

TEST_F(StudioTest, BadInputIsReportedAndTheSessionStaysIntact) {
  ASSERT_TRUE(OpenSessionAndTake(*window_, session_, "s001-happy-1"));
  // A corrupt marker file: the error names it, the open take stays, nothing is written.
  const fs::path c3d = session_ / "takes" / "s002-happy-1" / "markers.c3d";
  std::string bytes = ReadText(c3d);
  bytes.resize(700);
  WriteText(c3d, bytes);
  QSignalSpy failed(context(), &StudioContext::TakeFailed);
  context()->OpenTake("s002-happy-1");
  ASSERT_TRUE(WaitUntil([&] { return failed.count() > 0; }));
  const QStringList errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("markers.c3d")) << errors[0].toStdString();
  EXPECT_EQ(context()->take()->id, "s001-happy-1");
  EXPECT_EQ(ReadText(c3d), bytes);
  // A session from a newer facecap: refused, the open session stays, no file changes.
  TempDir other;
  fs::copy(Pristine(), other / "newer", fs::copy_options::recursive);
  auto json = nlohmann::json::parse(ReadText(other / "newer" / "session.json"));
  json["version"] = 3;
  WriteText(other / "newer" / "session.json", json.dump());
  EXPECT_FALSE(context()->OpenSession(other / "newer"));
  const QStringList newer = TakeRecentErrors();
  ASSERT_EQ(newer.size(), 1);
  EXPECT_TRUE(newer[0].contains("newer")) << newer[0].toStdString();
  EXPECT_FALSE(fs::exists(other / "newer" / "catalog.sqlite"));
  EXPECT_EQ(context()->session()->dir(), fs::absolute(session_).lexically_normal());
}

TEST(StudioCommandLine, ScreenshotOfASessionAndClearErrors) {
  TempDir dir;
  fs::copy(Pristine(), dir / "session", fs::copy_options::recursive);
  const QString binary = QString::fromStdString((fs::path(FACECAP_BINARY_DIR) / "bin" / "facecap-studio").string());
  const fs::path png = ScreenshotPath("studio_cli");
  fs::remove(png);
  QProcess process;
  process.start(binary, {QString::fromStdString((dir / "session").string()), "--take", "s001-happy-1", "--frame", "90",
                         "--panel", "browser", "--size", "1280x800", "--screenshot", QString::fromStdString(png.string())});
  ASSERT_TRUE(process.waitForFinished(60000));
  EXPECT_EQ(process.exitCode(), 0) << process.readAllStandardError().toStdString();
  const QImage image(QString::fromStdString(png.string()));
  ASSERT_FALSE(image.isNull());
  EXPECT_EQ(image.width(), 1280);
  const auto c = StateColor(MarkerState::kMeasured, false);
  EXPECT_GT(CountPixelsNear(image, c[0], c[1], c[2], 40), 300);

  process.start(binary, {QString::fromStdString((dir / "session").string()), "--take", "s009-angry-4", "--screenshot",
                         QString::fromStdString((dir / "x.png").string())});
  ASSERT_TRUE(process.waitForFinished(60000));
  EXPECT_EQ(process.exitCode(), 1);
  EXPECT_TRUE(process.readAllStandardError().contains("s009-angry-4"));
  EXPECT_FALSE(fs::exists(dir / "x.png"));
  process.start(binary, {QString::fromStdString((dir / "missing").string()), "--screenshot", QString::fromStdString((dir / "y.png").string())});
  ASSERT_TRUE(process.waitForFinished(60000));
  EXPECT_EQ(process.exitCode(), 1);
  EXPECT_TRUE(process.readAllStandardError().contains("is not a folder"));
}

}  // namespace
}  // namespace facecap::test

// Long-running workflows through the real panels: clean a gap (preview, fill, undo, redo, save and
// reopen), record 2 s from an in-process emulated QTM tracker into a session and see the take in
// the catalog and the browser, run prep off the UI thread (and cancel it). While they run, a 5 ms
// timer on the UI thread measures the longest gap between its ticks: the UI never stalls.
#include <algorithm>
#include <array>
#include <filesystem>

#include <gtest/gtest.h>
#include <QApplication>
#include <QComboBox>
#include <QLabel>
#include <QElapsedTimer>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTest>
#include <QTimer>
#include <QUndoStack>
#include <nlohmann/json.hpp>

#include "acquisition/catalog/catalog.h"
#include "acquisition/qtm/tracker_server.h"
#include "core/io/registry.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_panel.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/marker_scene.h"
#include "viewer/marker_view.h"
#include "viewer/prep_panel.h"
#include "viewer/recording_panel.h"
#include "viewer/residual_plot.h"
#include "viewer/session_browser.h"
#include "viewer/studio_context.h"
#include "viewer/takes_table_model.h"
#include "viewer/timeline_tracks.h"
#include "viewer/vtk_gl_widget.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

// Counts the events of one type an object receives while it lives.
class EventCounter : public QObject {
 public:
  EventCounter(QObject* target, QEvent::Type type, int* count) : target_(target), type_(type), count_(count) {
    target_->installEventFilter(this);
  }
  ~EventCounter() override { target_->removeEventFilter(this); }
  bool eventFilter(QObject*, QEvent* event) override {
    if (event->type() == type_) ++*count_;
    return false;
  }

 private:
  QObject* target_;
  QEvent::Type type_;
  int* count_;
};
using core::Emotion;
using namespace facecap::viewer;

TEST(StudioWorkflows, CleaningFillsAGapWithUndoRedoAndSaves) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 2, {Emotion::kNeutral, Emotion::kHappy}, 11);
  // A take with a gap away from its edges (the simulator lists its occlusions in take.json).
  std::string take_id, marker_name;
  std::int64_t gap_first = 0, gap_frames = 0;
  for (const auto& entry : fs::directory_iterator(session / "takes")) {
    const auto json = nlohmann::json::parse(ReadText(entry.path() / "take.json"));
    for (const auto& gap : json["gaps"])
      if (take_id.empty() && gap["first_frame"].get<int>() > 5 && gap["first_frame"].get<int>() + gap["frames"].get<int>() + 5 < json["frames"].get<int>()) {
        take_id = entry.path().filename().string();
        marker_name = gap["marker"];
        gap_first = gap["first_frame"];
        gap_frames = gap["frames"];
      }
  }
  ASSERT_FALSE(take_id.empty());
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session, take_id));
  StudioContext* context = window->context();
  CleaningPanel* cleaning = window->cleaning();
  window->ShowPanel("cleaning");
  const int m = context->take()->lab.FindMarker(marker_name);
  context->SelectMarker(m);
  context->SetFrame(gap_first > 3 ? gap_first - 3 : 0);
  ASSERT_TRUE(cleaning->SelectGapAtCursor());
  cleaning->SetMethod(prep::GapFillOptions::Method::kPchip);

  bool ok = false;
  ASSERT_TRUE(WaitForJob(cleaning->Preview(), &ok));
  EXPECT_TRUE(ok);
  EXPECT_TRUE(cleaning->last_result().contains("would be filled")) << cleaning->last_result().toStdString();
  EXPECT_FALSE(context->take()->lab.IsPresent(gap_first, m)) << "a preview must not change the take";
  EXPECT_EQ(context->undo_stack()->count(), 0);

  ASSERT_TRUE(WaitForJob(cleaning->Fill(), &ok));
  EXPECT_TRUE(ok);
  EXPECT_TRUE(cleaning->last_result().contains(QString("%1 samples filled").arg(gap_frames))) << cleaning->last_result().toStdString();
  EXPECT_EQ(context->undo_stack()->count(), 1);
  EXPECT_TRUE(context->take()->lab.IsPresent(gap_first, m));
  EXPECT_EQ(context->take()->lab.flags(gap_first, m), core::kFilled | core::kEdited);
  context->SetFrame(gap_first);
  // Drawn in the documented filled colour (orange), in the 3D view and the timeline's strip.
  EXPECT_EQ(window->marker_view()->frame_points().states[m], MarkerState::kFilled);
  EXPECT_EQ(StateColor(window->marker_view()->frame_points().states[m], false), (std::array<unsigned char, 3>{255, 150, 30}));
  const auto filled_runs = StateRuns(context->take()->lab, m, MarkerState::kFilled);
  EXPECT_TRUE(std::any_of(filled_runs.begin(), filled_runs.end(), [&](const SampleRun& run) { return run.first <= gap_first && gap_first < run.end(); }));
  for (const SampleRun& run : StateRuns(context->take()->lab, m, MarkerState::kEdited))
    EXPECT_FALSE(run.first <= gap_first && gap_first < run.end()) << "a filled sample drawn as edited";
  EXPECT_EQ(StripColor(MarkerState::kFilled).rgb(), QColor(255, 150, 30).rgb());
  SaveWindowShot(*window, "studio_cleaning_filled");

  context->undo_stack()->undo();
  EXPECT_FALSE(context->take()->lab.IsPresent(gap_first, m));
  EXPECT_EQ(window->marker_view()->frame_points().states[m], MarkerState::kMissing);
  context->undo_stack()->redo();
  EXPECT_TRUE(context->take()->lab.IsPresent(gap_first, m));

  // Delete a stretch of another marker, undo it, then save the fill.
  const int other = context->take()->lab.FindMarker("NoseTip");
  context->SelectMarker(other);
  cleaning->SetRange(10, 20);
  ASSERT_TRUE(cleaning->Delete());
  EXPECT_FALSE(context->take()->lab.IsPresent(15, other));
  context->undo_stack()->undo();
  EXPECT_TRUE(context->take()->lab.IsPresent(15, other));
  EXPECT_TRUE(cleaning->dirty());

  ASSERT_TRUE(WaitForJob(cleaning->Save(), &ok));
  EXPECT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_FALSE(cleaning->dirty());
  const auto json = nlohmann::json::parse(ReadText(session / "takes" / take_id / "take.json"));
  const auto& entry = json["history"].back();
  EXPECT_EQ(entry["stage"], "studio edit");
  ASSERT_EQ(entry["edits"].size(), 1u);  // the undone delete is not part of the take
  EXPECT_EQ(entry["filled_samples"].get<std::int64_t>(), gap_frames);
  EXPECT_TRUE(fs::exists(session / "takes" / take_id / "markers_original.c3d"));

  // Export as TRC (the markers as edited) on a worker thread.
  ASSERT_TRUE(WaitForJob(window->ExportTake(QString::fromStdString((dir / "export.trc").string())), &ok));
  EXPECT_TRUE(ok);
  EXPECT_TRUE(io::ReadTake(dir / "export.trc").IsPresent(gap_first, m));

  // Reopened, the take keeps the fill and its flags.
  QSignalSpy opened(context, &StudioContext::TakeOpened);
  context->OpenTake(take_id);
  ASSERT_TRUE(WaitUntil([&] { return opened.count() > 0 && !context->head_pending(); }));
  EXPECT_EQ(context->take()->lab.flags(gap_first, m), core::kFilled | core::kEdited);
  EXPECT_TRUE(context->take()->HasHead());
  EXPECT_EQ(context->undo_stack()->count(), 0);
}

TEST(StudioWorkflows, RecordsTwoSecondsFromTheEmulatedTracker) {
  TempDir dir;
  const fs::path source = SimulateSession(dir / "source", 1, {Emotion::kHappy}, 21);
  acq::qtm::EmulatedTrackerOptions tracker_options;
  tracker_options.port = 0;
  tracker_options.loop = true;
  tracker_options.pause_between_takes_s = 0.05;
  acq::qtm::EmulatedTracker tracker(acq::qtm::EmulatedTracker::LoadSessionTakes(source), tracker_options);
  tracker.Start();
  // An empty session to record into: the source's description, no takes.
  const fs::path target = dir / "recorded";
  fs::create_directories(target);
  for (const char* file : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(source / file, target / file);

  auto window = ShownWindow();
  StudioContext* context = window->context();
  ASSERT_TRUE(context->OpenSession(target));
  window->ShowPanel("recording");
  RecordingPanel* panel = window->recording();
  RecordingWorker* worker = panel->worker();
  EXPECT_EQ(window->browser()->model()->rowCount(), 0);
  EXPECT_FALSE(panel->prompt_text().isEmpty());
  panel->SetEmotion("happy");
  panel->url_box()->setEditText(QString("qtm://127.0.0.1:%1").arg(tracker.port()));
  QSignalSpy streaming(worker, &RecordingWorker::Streaming);
  QSignalSpy started(worker, &RecordingWorker::TakeStarted);
  QSignalSpy finished(worker, &RecordingWorker::TakeFinished);
  QSignalSpy statuses(worker, &RecordingWorker::StatusChanged);
  ASSERT_TRUE(panel->ConnectSource());
  ASSERT_TRUE(WaitUntil([&] { return streaming.count() > 0; }, 15000)) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_EQ(streaming[0][0].toStringList().size(), 29);

  // The live view's first frames compile VTK's shaders (once per run, ~0.1–0.2 s in software GL):
  // let them pass before the stall meter starts.
  ASSERT_TRUE(WaitUntil([&] { return panel->live_frames() > 5; }, 10000));
  // The live view keeps its size while the status line changes (a resize costs a new VTK
  // framebuffer: the longest UI-thread stalls of a recording were those).
  auto* live_view = panel->findChild<VtkGlWidget*>();
  ASSERT_TRUE(live_view);
  int live_view_resizes = 0;
  EventCounter resize_counter(live_view, QEvent::Resize, &live_view_resizes);
  double worst_ms = 0;
  bool kept_turning = false;
  {
    StallMeter meter;
    ASSERT_TRUE(panel->StartTake());
    ASSERT_TRUE(WaitUntil([&] { return started.count() > 0; }, 5000));
    QTest::qWait(2000);
    panel->StopTake();
    ASSERT_TRUE(WaitUntil([&] { return finished.count() > 0; }, 15000)) << TakeRecentErrors().join("; ").toStdString();
    worst_ms = meter.worst_ms();
    kept_turning = meter.KeptTurning();
  }
  const QString take_id = finished[0][0].toString();
  const qint64 rows = finished[0][1].toLongLong();
  std::printf("recorded %s: %lld rows in ~2 s; %d live frames drawn; longest UI-thread gap %.1f ms\n",
              qUtf8Printable(take_id), static_cast<long long>(rows), panel->live_frames(), worst_ms);
  EXPECT_TRUE(take_id.endsWith("-happy-1")) << take_id.toStdString();
  // Counted, not clocked: at most what the tracker served, and more than one of the two seconds
  // even when a busy machine slows the tracker.
  EXPECT_LE(static_cast<std::uint64_t>(rows), tracker.frames_served());
  EXPECT_GT(rows, 60);
  EXPECT_GT(panel->live_frames(), 5);  // drawn live (how fast is bench_studio_stalls')
  EXPECT_GT(statuses.count(), 3);
  EXPECT_TRUE(kept_turning) << worst_ms << " ms";
  EXPECT_EQ(live_view_resizes, 0);
  // The take is in the catalog and the browser, with the files the recorder writes.
  const auto row = acq::Catalog::Open(target).FindTake(take_id.toStdString());
  ASSERT_TRUE(row);
  EXPECT_EQ(row->emotion, "happy");
  EXPECT_EQ(row->status, "recorded");
  EXPECT_EQ(row->frames, rows);
  for (const char* file : {"journal.fcj", "markers.c3d", "take.json"})
    EXPECT_TRUE(fs::exists(target / "takes" / take_id.toStdString() / file)) << file;
  // (The spy sees the worker's signal at once; the panel's queued slot reloads the browser next.)
  EXPECT_TRUE(WaitUntil([&] { return window->browser()->model()->FindRow(take_id.toStdString()) >= 0; }, 5000));
  SaveWindowShot(*window, "studio_recording");
  // A retake of the same prompt becomes take 2; the recording is open in the studio afterwards.
  finished.clear();
  ASSERT_TRUE(panel->Retake());
  QTest::qWait(500);
  panel->StopTake();
  ASSERT_TRUE(WaitUntil([&] { return finished.count() > 0; }, 15000));
  EXPECT_TRUE(finished[0][0].toString().endsWith("-happy-2")) << finished[0][0].toString().toStdString();
  panel->DisconnectSource();
  tracker.Stop();
  QSignalSpy opened(context, &StudioContext::TakeOpened);
  context->OpenTake(take_id.toStdString());
  ASSERT_TRUE(WaitUntil([&] { return opened.count() > 0; }));
  EXPECT_EQ(context->take()->frames(), rows);
}

TEST(StudioWorkflows, ATrackerThatVanishesMidTakeIsShownAndTheTakeIsKept) {
  TempDir dir;
  const fs::path source = SimulateSession(dir / "source", 1, {Emotion::kNeutral}, 41);
  acq::qtm::EmulatedTrackerOptions tracker_options;
  tracker_options.port = 0;
  tracker_options.loop = true;
  auto tracker = std::make_unique<acq::qtm::EmulatedTracker>(acq::qtm::EmulatedTracker::LoadSessionTakes(source), tracker_options);
  tracker->Start();
  const fs::path target = dir / "recorded";
  fs::create_directories(target);
  for (const char* file : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(source / file, target / file);
  auto window = ShownWindow();
  ASSERT_TRUE(window->context()->OpenSession(target));
  RecordingPanel* panel = window->recording();
  panel->url_box()->setEditText(QString("qtm://127.0.0.1:%1").arg(tracker->port()));
  QSignalSpy streaming(panel->worker(), &RecordingWorker::Streaming);
  QSignalSpy finished(panel->worker(), &RecordingWorker::TakeFinished);
  ASSERT_TRUE(panel->ConnectSource());
  ASSERT_TRUE(WaitUntil([&] { return streaming.count() > 0; }, 15000));
  ASSERT_TRUE(panel->StartTake());
  QTest::qWait(700);
  tracker.reset();  // the tracker goes away mid-take
  auto* status = panel->findChild<QLabel*>("source_status");
  ASSERT_TRUE(WaitUntil([&] { return status->text().startsWith("disconnected") || status->text().startsWith("stalled"); }, 10000))
      << status->text().toStdString();
  std::printf("status shown: %s\n", qUtf8Printable(status->text()));
  panel->StopTake();
  ASSERT_TRUE(WaitUntil([&] { return finished.count() > 0; }, 15000)) << TakeRecentErrors().join("; ").toStdString();
  const QString take_id = finished[0][0].toString();
  EXPECT_GT(finished[0][1].toLongLong(), 20);
  EXPECT_TRUE(fs::exists(target / "takes" / take_id.toStdString() / "markers.c3d"));
  EXPECT_TRUE(acq::Catalog::Open(target).FindTake(take_id.toStdString()).has_value());
  panel->DisconnectSource();
}

TEST(StudioWorkflows, TheRecordingPanelServesASessionThroughItsOwnEmulatedTracker) {
  TempDir dir;
  const fs::path source = SimulateSession(dir / "source", 1, {Emotion::kSad}, 51);
  fs::create_directories(dir / "recorded");
  for (const char* file : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(source / file, dir / "recorded" / file);
  auto window = ShownWindow();
  ASSERT_TRUE(window->context()->OpenSession(dir / "recorded"));
  RecordingPanel* panel = window->recording();
  bool ok = false;
  ASSERT_TRUE(WaitForJob(panel->ServeSession(source), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  ASSERT_GT(panel->served_port(), 0);
  EXPECT_EQ(panel->url_box()->currentText(), QString("qtm://127.0.0.1:%1").arg(panel->served_port()));
  QSignalSpy streaming(panel->worker(), &RecordingWorker::Streaming);
  ASSERT_TRUE(panel->ConnectSource());
  ASSERT_TRUE(WaitUntil([&] { return streaming.count() > 0 && panel->live_frames() > 5; }, 15000));
  panel->DisconnectSource();
  // A session without takes cannot be served: a clear error, no tracker.
  ASSERT_TRUE(WaitForJob(panel->ServeSession(dir / "recorded"), &ok));
  EXPECT_FALSE(ok);
  EXPECT_EQ(panel->served_port(), 0);
  EXPECT_EQ(TakeRecentErrors().size(), 1);
}

TEST(StudioWorkflows, PrepRunsOffTheUiThreadWithProgressAndCancel) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 1, {Emotion::kNeutral, Emotion::kSad}, 31);
  auto window = ShownWindow();
  StudioContext* context = window->context();
  ASSERT_TRUE(context->OpenSession(session));
  window->ShowPanel("prep");
  PrepPanel* prep = window->prep();

  // Cancel right away: reported as cancelled, nothing reported as an error.
  bool ok = true;
  BackgroundJob* cancelled = prep->Run();
  ASSERT_TRUE(cancelled);
  prep->Cancel();
  ASSERT_TRUE(WaitForJob(cancelled, &ok));
  EXPECT_FALSE(ok);
  EXPECT_TRUE(TakeRecentErrors().isEmpty());

  double worst_ms = 0;
  bool kept_turning = false;
  int progress_events = 0;
  {
    StallMeter meter;
    BackgroundJob* job = prep->Run();
    ASSERT_TRUE(job);
    QObject::connect(job, &BackgroundJob::Progress, [&] { ++progress_events; });
    ASSERT_TRUE(WaitForJob(job, &ok, 120000));
    worst_ms = meter.worst_ms();
    kept_turning = meter.KeptTurning();
  }
  EXPECT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const prep::PrepReport& report = prep->last_report();
  ASSERT_EQ(report.takes.size(), 2u);
  for (const auto& take : report.takes) EXPECT_TRUE(take.ok) << take.id << ": " << take.failed_stage << " " << take.error;
  std::printf("prep of 2 takes in %.2f s: %d progress updates; longest UI-thread gap %.1f ms\n", report.seconds,
              progress_events, worst_ms);
  EXPECT_GT(progress_events, 0);
  EXPECT_TRUE(kept_turning) << worst_ms << " ms";
  EXPECT_EQ(prep->summary()->rowCount(), 2);
  EXPECT_EQ(prep->summary()->item(0, 7)->text(), "ok");
  EXPECT_TRUE(fs::exists(session / "corpus.h5"));
  for (const auto& row : acq::Catalog::Open(session).Takes()) EXPECT_EQ(row.status, "labelled") << row.id;
  // The browser shows the new statuses, and the prepped take now has per-take audio and sync.
  EXPECT_EQ(window->browser()->model()->row(0).status, "labelled");
  ASSERT_TRUE(OpenSessionAndTake(*window, session, report.takes[0].id));
  ASSERT_TRUE(context->audio());
  EXPECT_EQ(context->audio()->source, "takes/" + report.takes[0].id + "/audio.wav");
  ASSERT_TRUE(context->labels());
  EXPECT_NE(context->labels()->source().origin.find("prep sync"), std::string::npos) << context->labels()->source().origin;
  window->ShowPanel("prep");
  // Selecting a summary row plots that take's head-fit residual per frame (computed off the UI
  // thread): one value per frame, its median near the summary's.
  const ResidualPlot* plot = prep->residual_plot();
  prep->summary()->setCurrentCell(1, 0);
  ASSERT_TRUE(WaitUntil([&] { return plot->take().toStdString() == report.takes[1].id && !plot->residuals().empty(); }));
  EXPECT_EQ(static_cast<std::int64_t>(plot->residuals().size()), report.takes[1].frames);
  EXPECT_LT(plot->invalid_frames(), report.takes[1].frames / 10);
  EXPECT_GT(plot->median_mm(), 0.0);
  EXPECT_NEAR(plot->median_mm(), report.takes[1].head_residual_mm, 0.25 * report.takes[1].head_residual_mm + 0.01);
  EXPECT_GE(plot->p95_mm(), plot->median_mm());
  std::printf("head residual of %s: median %.3f mm (prep summary %.3f mm), p95 %.3f mm\n", report.takes[1].id.c_str(),
              plot->median_mm(), report.takes[1].head_residual_mm, plot->p95_mm());
  SaveWindowShot(*window, "studio_prep");
}

}  // namespace
}  // namespace facecap::test

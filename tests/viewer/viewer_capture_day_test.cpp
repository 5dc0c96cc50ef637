// A capture day in the studio, through its real widgets and a real audio path: an emulated QTM
// tracker in this process serves a simulated session while its sound card (a private PulseAudio
// daemon's null sink) plays each take's audio; the Recording panel records markers from the
// tracker (driving its captures) and audio from the sink's monitor; the recorded take is then
// trimmed in the cleaning panel and saved, prepped from the prep panel (sync finds the trimmed take
// in its own recording), and trained on from the training panel.
#include <cmath>

#include <gtest/gtest.h>
#include <QCheckBox>
#include <QComboBox>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTest>

#include "acquisition/audio/pulse_server.h"
#include "acquisition/audio/session_audio_player.h"
#include "acquisition/qtm/tracker_server.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/take_info.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_panel.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/prep_panel.h"
#include "viewer/recording_panel.h"
#include "viewer/studio_context.h"
#include "viewer/training_panel.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

TEST(StudioCaptureDay, RecordsMarkersAndAudioThenTrimsPrepsAndTrains) {
  acq::PrivatePulseServer sound_card;
  TempDir dir;
  const fs::path source = SimulateSession(dir / "source", 3, {Emotion::kHappy}, 23);
  std::vector<core::Take> served = acq::qtm::EmulatedTracker::LoadSessionTakes(source);
  std::vector<std::string> ids;
  for (const auto& take : served) ids.push_back(take.metadata.at("take_id"));
  const acq::AudioSinkOptions sink_options = acq::SessionAudioPlayer::SoundCardSinkOptions(sound_card.server());
  acq::SessionAudioPlayer player(acq::ServedSessionAudio(source, ids), [&](const acq::AudioFormat& format) {
    return acq::OpenAudioSink(sound_card.sink_url(), format, sink_options);
  });
  player.Start();
  acq::qtm::EmulatedTrackerOptions tracker_options;
  tracker_options.port = 0;
  tracker_options.autostart = false;  // the studio drives the captures (QTM master mode)
  tracker_options.capture_start_delay_s = acq::SessionAudioPlayer::kCaptureStartDelayS;
  tracker_options.on_capture_started = [&player](std::size_t take, auto frame0) { player.CaptureStarted(take, frame0); };
  acq::qtm::EmulatedTracker tracker(served, tracker_options);
  tracker.Start();

  // The lab's session: details, layout and prompts, and the sentences' transcription standing in
  // for the aligner.
  const fs::path session = dir / "day";
  fs::create_directories(session);
  for (const char* name : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(source / name, session / name);
  for (const auto& id : ids) {
    fs::create_directories(session / "truth" / id);
    fs::copy_file(source / "truth" / id / "phones.TextGrid", session / "truth" / id / "phones.TextGrid");
  }
  auto window = ShownWindow();
  ASSERT_TRUE(window->context()->OpenSession(session)) << TakeRecentErrors().join("; ").toStdString();
  window->ShowPanel("recording");
  RecordingPanel* panel = window->recording();
  panel->SetEmotion("happy");
  panel->SetPrompt(0);
  panel->drive_box()->setChecked(true);
  panel->url_box()->setEditText(QString("qtm://127.0.0.1:%1").arg(tracker.port()));
  panel->audio_box()->setEditText(QString::fromStdString(sound_card.monitor_url()));
  panel->audio_server_box()->setText(QString::fromStdString(sound_card.server()));
  QSignalSpy streaming(panel->worker(), &RecordingWorker::Streaming);
  QSignalSpy started(panel->worker(), &RecordingWorker::TakeStarted);
  // The panel's TakeRecorded, not the worker's TakeFinished: the worker emits from its own thread,
  // so a spy on it can fire before the panel has advanced the prompt in the GUI thread, and the
  // next click would record the same prompt again.
  QSignalSpy finished(panel, &RecordingPanel::TakeRecorded);
  QSignalSpy failed(panel->worker(), &RecordingWorker::TakeFailed);
  ASSERT_TRUE(panel->ConnectSource());
  ASSERT_TRUE(WaitUntil([&] { return streaming.count() > 0; }, 15000)) << TakeRecentErrors().join("; ").toStdString();

  // Each take: Record starts the tracker's capture; it ends by itself with the served take, and
  // Stop then ends the take (the audio after the last frame comes with it).
  for (std::size_t k = 0; k < served.size(); ++k) {
    const int before = finished.count();
    const std::uint64_t served_before = tracker.frames_served();
    QTest::mouseClick(panel->findChild<QPushButton*>("start_take"), Qt::LeftButton);
    ASSERT_TRUE(WaitUntil([&] { return started.count() > static_cast<int>(k) || failed.count() > 0; }, 10000));
    ASSERT_EQ(failed.count(), 0) << failed[0][1].toString().toStdString();
    ASSERT_TRUE(WaitUntil([&] { return tracker.frames_served() >= served_before + served[k].frame_count() && !tracker.capturing(); },
                          30000));
    QTest::mouseClick(panel->findChild<QPushButton*>("stop_take"), Qt::LeftButton);
    ASSERT_TRUE(WaitUntil([&] { return finished.count() > before; }, 15000)) << TakeRecentErrors().join("; ").toStdString();
  }
  panel->DisconnectSource();
  ASSERT_EQ(failed.count(), 0) << failed[0][1].toString().toStdString();
  for (std::size_t k = 0; k < served.size(); ++k) {
    const std::string id = finished[static_cast<int>(k)][0].toString().toStdString();
    EXPECT_EQ(id, ids[k]);  // the prompts advanced with the takes, numbered as the CLI numbers them
    const core::TakeInfo info = core::TakeInfo::Load(core::TakeInfoPath(session, id));
    ASSERT_EQ(info.audio_file, "takes/" + id + "/recording.wav");
    const core::AudioTrack audio = io::ReadAudio(session / *info.audio_file);
    EXPECT_GT(audio.duration_s(), served[k].duration_s());
    EXPECT_TRUE(core::SamePositions(served[k], io::ReadC3d(session / "takes" / id / "markers.c3d"))) << id;
  }

  // Trim the first take to rows [30, frames − 10) and save it.
  const std::string trimmed = ids[0];
  ASSERT_TRUE(OpenSessionAndTake(*window, session, trimmed));
  window->ShowPanel("cleaning");
  CleaningPanel* cleaning = window->cleaning();
  const std::int64_t frames = served[0].frame_count();
  cleaning->SetRange(30, frames - 10);
  ASSERT_TRUE(cleaning->Trim()) << TakeRecentErrors().join("; ").toStdString();
  bool ok = false;
  ASSERT_TRUE(WaitForJob(cleaning->Save(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  ASSERT_TRUE(WaitUntil([&] { return window->context()->take() && window->context()->take()->frames() == frames - 40; }));

  // Prep from the prep panel: every take synced from its own recording, the trimmed one included.
  window->ShowPanel("prep");
  PrepPanel* prep = window->prep();
  prep->truth_labels_box()->setChecked(true);
  ASSERT_TRUE(WaitForJob(prep->Run(), &ok, 180000));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  ASSERT_EQ(prep->last_report().takes.size(), served.size());
  for (const auto& take : prep->last_report().takes) EXPECT_TRUE(take.ok) << take.id << ": " << take.error;
  const core::TakeInfo cut = core::TakeInfo::Load(core::TakeInfoPath(session, trimmed));
  EXPECT_EQ(cut.frames, frames - 40);
  const core::HistoryEntry* fit = cut.LastEntry(core::Stage::kSync, "offset_s");
  ASSERT_NE(fit, nullptr);
  EXPECT_EQ(fit->details["capture_frames"], frames);  // found by its whole capture
  EXPECT_LT(fit->details["jitter_max_ms"].get<double>(), 0.05);
  ASSERT_TRUE(fs::exists(session / "corpus.h5"));

  // And train on it from the training panel.
  window->ShowPanel("training");
  TrainingPanel* training = window->training();
  ASSERT_TRUE(WaitUntil([&] { return training->corpus_emotions() == QStringList{"happy"}; }));
  training->components_box()->setValue(2);
  training->iterations_box()->setValue(5);
  ASSERT_TRUE(WaitForJob(training->Train(), &ok, 300000));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_TRUE(fs::exists(training->models_dir() / "happy.json"));
  tracker.Stop();
  player.Stop();
  EXPECT_EQ(player.error(), "");
}

}  // namespace
}  // namespace facecap::test

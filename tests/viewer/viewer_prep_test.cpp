// Prep on the takes selected in the session browser ("Selected takes only"), and the timeline's
// audio: the segment picked for a start frame and speed (values), the pull source's resampling,
// and, without an audio device (xvfb CI), the note in the timeline while playback still advances.
#include <filesystem>

#include <gtest/gtest.h>
#include <QAudioDevice>
#include <QAudioFormat>
#include <QCheckBox>
#include <QLabel>
#include <QMediaDevices>
#include <QTableView>
#include <QTableWidget>
#include <QTest>

#include "acquisition/catalog/catalog.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/audio_playback.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/playback_clock.h"
#include "viewer/prep_panel.h"
#include "viewer/session_browser.h"
#include "viewer/studio_context.h"
#include "viewer/takes_table_model.h"
#include "viewer/timeline_panel.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

TEST(StudioPrep, SelectedTakesOnlyPreparesTheBrowserSelection) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 3, {Emotion::kNeutral}, 41);
  auto window = ShownWindow();
  StudioContext* context = window->context();
  ASSERT_TRUE(context->OpenSession(session));
  SessionBrowser* browser = window->browser();
  ASSERT_EQ(browser->model()->rowCount(), 3);
  const std::string chosen = "s002-neutral-1";
  ASSERT_TRUE(browser->SelectTake(chosen));
  // The browser publishes its selection through the context; the prep panel reads it there.
  ASSERT_EQ(context->selected_takes(), std::vector<std::string>{chosen});
  window->ShowPanel("prep");
  PrepPanel* prep = window->prep();
  EXPECT_EQ(prep->selected_only()->text(), "Selected takes only (1 selected)");
  QTest::mouseClick(prep->selected_only(), Qt::LeftButton, {}, QPoint(8, prep->selected_only()->height() / 2));
  ASSERT_TRUE(prep->selected_only()->isChecked());

  bool ok = false;
  BackgroundJob* job = prep->Run();
  ASSERT_TRUE(job);
  ASSERT_TRUE(WaitForJob(job, &ok, 120000));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const prep::PrepReport& report = prep->last_report();
  ASSERT_EQ(report.takes.size(), 1u);
  EXPECT_EQ(report.takes[0].id, chosen);
  EXPECT_TRUE(report.takes[0].ok) << report.takes[0].failed_stage << ": " << report.takes[0].error;
  ASSERT_EQ(prep->summary()->rowCount(), 1);
  EXPECT_EQ(prep->summary()->item(0, 0)->text().toStdString(), chosen);
  EXPECT_EQ(prep->summary()->item(0, 7)->text(), "ok");
  const auto* result = prep->findChild<QLabel*>("prep_result");
  ASSERT_TRUE(result);
  EXPECT_TRUE(result->text().contains("1 of 1 takes prepared")) << result->text().toStdString();
  EXPECT_TRUE(result->text().contains("export skipped")) << result->text().toStdString();
  EXPECT_FALSE(fs::exists(session / "corpus.h5"));
  // Only the chosen take moved on in the catalog, and the browser shows it (still selected).
  for (const auto& row : acq::Catalog::Open(session).Takes())
    EXPECT_EQ(row.status, row.id == chosen ? "labelled" : "recorded") << row.id;
  const int row = browser->model()->FindRow(chosen);
  ASSERT_GE(row, 0);
  EXPECT_EQ(browser->model()->row(row).status, "labelled");

  // With nothing selected the panel says so instead of preparing the whole session.
  browser->table()->clearSelection();
  EXPECT_TRUE(context->selected_takes().empty());
  EXPECT_EQ(prep->Run(), nullptr);
  const QStringList errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("no take is selected")) << errors[0].toStdString();
}

TEST(StudioAudio, SegmentForAStartFrameAtTheTakeAndAudioRates) {
  SpeechPcm speech;
  speech.rate_hz = 48000;
  speech.start_s = 0.0;
  speech.samples.assign(48000 * 10, 0);  // 10 s
  // Frame 90 of a 60 Hz take is 1.5 s: sample 72 000 at 48 kHz, read 1:1 into a 48 kHz output.
  AudioSegment s = PickAudioSegment(90, 60.0, speech, 1.0, 48000);
  EXPECT_EQ(s.first_sample, 72000);
  EXPECT_DOUBLE_EQ(s.source_step, 1.0);
  EXPECT_TRUE(s.audible);
  // 100 Hz take, frame 250 (2.5 s) at 44.1 kHz audio into a 48 kHz output at 2×.
  speech.rate_hz = 44100;
  s = PickAudioSegment(250, 100.0, speech, 2.0, 48000);
  EXPECT_EQ(s.first_sample, 110250);
  EXPECT_DOUBLE_EQ(s.source_step, 2.0 * 44100 / 48000);
  // Audio that starts before frame 0 (cut from the session recording): frame 0 is 0.25 s in.
  speech.rate_hz = 48000;
  speech.start_s = -0.25;
  EXPECT_EQ(PickAudioSegment(0, 60.0, speech, 1.0, 48000).first_sample, 12000);
  // …or after it: silence first (a negative index).
  speech.start_s = 0.1;
  EXPECT_EQ(PickAudioSegment(0, 60.0, speech, 0.5, 48000).first_sample, -4800);
  EXPECT_DOUBLE_EQ(PickAudioSegment(0, 60.0, speech, 0.5, 48000).source_step, 0.5);
  // Past the end, or nonsense rates: nothing to play.
  speech.start_s = 0.0;
  EXPECT_FALSE(PickAudioSegment(601, 60.0, speech, 1.0, 48000).audible);
  EXPECT_TRUE(PickAudioSegment(599, 60.0, speech, 1.0, 48000).audible);
  EXPECT_FALSE(PickAudioSegment(10, 0.0, speech, 1.0, 48000).audible);
  EXPECT_FALSE(PickAudioSegment(10, 60.0, speech, 0.0, 48000).audible);
}

TEST(StudioAudio, SourceResamplesAndCopiesTheSpeechToEveryChannel) {
  auto speech = std::make_shared<SpeechPcm>();
  speech->rate_hz = 8000;
  speech->samples = {0, 1000, 2000, 3000, 4000};
  QAudioFormat format;
  format.setSampleRate(16000);
  format.setChannelCount(2);
  format.setSampleFormat(QAudioFormat::Int16);
  SpeechSource source;
  // Half speed into twice the rate: a step of 0.25 source samples, linear in between.
  source.Reset(speech, PickAudioSegment(0, 60.0, *speech, 0.5, 16000), format);
  ASSERT_TRUE(source.open(QIODevice::ReadOnly | QIODevice::Unbuffered));
  const QByteArray bytes = source.read(6 * 2 * 2);
  ASSERT_EQ(bytes.size(), 24);
  const auto* v = reinterpret_cast<const std::int16_t*>(bytes.constData());
  const std::int16_t expected[] = {0, 250, 500, 750, 1000, 1250};
  for (int f = 0; f < 6; ++f) {
    EXPECT_NEAR(v[2 * f], expected[f], 1) << f;
    EXPECT_EQ(v[2 * f + 1], v[2 * f]) << f;
  }
  // Past the samples: silence, not an end of stream (the timeline stops the sink).
  source.close();
  source.Reset(speech, {.first_sample = 10, .source_step = 1.0, .audible = true}, format);
  ASSERT_TRUE(source.open(QIODevice::ReadOnly | QIODevice::Unbuffered));
  const QByteArray after = source.read(8);
  ASSERT_EQ(after.size(), 8);
  EXPECT_EQ(after, QByteArray(8, '\0'));
}

TEST(StudioAudio, WithoutADeviceTheTimelineSaysSoAndPlaysSilently) {
  if (!QMediaDevices::audioOutputs().isEmpty()) GTEST_SKIP() << "this machine has an audio output";
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 1, {Emotion::kHappy}, 43);
  auto window = ShownWindow();
  ASSERT_TRUE(OpenSessionAndTake(*window, session, "s001-happy-1"));
  StudioContext* context = window->context();
  // The take's speech is there to be played (cut from the session recording through its sync)…
  ASSERT_TRUE(context->audio());
  ASSERT_TRUE(context->audio()->speech);
  const SpeechPcm& speech = *context->audio()->speech;
  EXPECT_NEAR(static_cast<double>(speech.samples.size()) / speech.rate_hz, context->take()->lab.duration_s(), 0.01);
  // …but there is no output: the note shows, mute is off, and playback advances on the clock.
  TimelinePanel* timeline = window->timeline();
  EXPECT_TRUE(timeline->audio_note()->isVisible());
  EXPECT_EQ(timeline->audio_note()->text(), "no audio device: playback is silent");
  EXPECT_FALSE(timeline->audio()->device_available());
  context->SetFrame(0);
  timeline->Play();
  ASSERT_TRUE(timeline->clock()->playing());
  EXPECT_FALSE(timeline->audio()->active());
  ASSERT_TRUE(WaitUntil([&] { return context->frame() > 30; }, 5000)) << context->frame();
  timeline->SetSpeed(2.0);
  const std::int64_t at = context->frame();
  ASSERT_TRUE(WaitUntil([&] { return context->frame() > at + 30; }, 5000)) << context->frame();
  timeline->Pause();
  EXPECT_FALSE(timeline->clock()->playing());
  EXPECT_FALSE(timeline->audio()->active());
  EXPECT_TRUE(TakeRecentErrors().isEmpty()) << TakeRecentErrors().join("; ").toStdString();
}

}  // namespace
}  // namespace facecap::test

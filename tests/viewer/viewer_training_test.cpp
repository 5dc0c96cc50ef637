// The training panel end to end through the real widgets: train two emotions of a tiny simulated
// corpus off the UI thread with the live error chart, the models on disk; synthesise a new
// sentence (the face alone) and a corpus sentence (beside its recorded take) into the 3D view.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <QComboBox>
#include <QElapsedTimer>
#include <QLineEdit>
#include <QSpinBox>
#include <QTest>
#include <QTimer>

#include "core/io/c3d.h"
#include "core/speech/viseme_map.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "training/model.h"
#include "training/synthesis.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/marker_view.h"
#include "viewer/rmse_chart.h"
#include "viewer/studio_context.h"
#include "viewer/synthesis_take.h"
#include "viewer/training_panel.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;


TEST(StudioTraining, TrainsWithLiveCurvesAndSynthesisesIntoThe3DView) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 4, {Emotion::kNeutral, Emotion::kHappy}, 71);
  prep::PrepOptions prep_options;
  prep_options.export_split.test_sentences_per_emotion = 1;
  const prep::PrepReport prepared = prep::RunPrep(session, prep_options);
  for (const auto& take : prepared.takes) ASSERT_TRUE(take.ok) << take.id << ": " << take.error;
  ASSERT_TRUE(fs::exists(session / "corpus.h5"));

  MainWindow window;
  window.resize(1280, 800);
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  TakeRecentErrors();
  ASSERT_TRUE(window.context()->OpenSession(session));
  ASSERT_TRUE(window.ShowPanel("training"));
  TrainingPanel* panel = window.training();
  ASSERT_TRUE(panel);
  EXPECT_EQ(panel->corpus(), session / "corpus.h5");
  ASSERT_TRUE(WaitUntil([&] { return panel->corpus_emotions().size() == 2; }));
  EXPECT_EQ(panel->checked_emotions(), (QStringList{"happy", "neutral"}));
  panel->components_box()->setValue(3);
  panel->iterations_box()->setValue(5);

  // Cancelled at once: no models.
  bool ok = true;
  BackgroundJob* cancelled = panel->Train();
  ASSERT_TRUE(cancelled);
  panel->Cancel();
  ASSERT_TRUE(WaitForJob(cancelled, &ok));
  EXPECT_FALSE(ok);
  EXPECT_FALSE(fs::exists(session / "models" / "happy.json"));
  EXPECT_TRUE(TakeRecentErrors().isEmpty());

  double worst_ms = 0;
  bool kept_turning = false;
  {
    StallMeter meter;
    BackgroundJob* job = panel->Train();
    ASSERT_TRUE(job);
    EXPECT_TRUE(panel->training());
    EXPECT_EQ(panel->Train(), nullptr);  // one training at a time
    ASSERT_TRUE(WaitForJob(job, &ok, 300000));
    worst_ms = meter.worst_ms();
    kept_turning = meter.KeptTurning();
  }
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const RmseChart* chart = panel->chart();
  std::printf("training: %d events, %d chart points in %d series; longest UI-thread gap %.1f ms\n",
              panel->events_received(), chart->point_count(), chart->series_count(), worst_ms);
  EXPECT_TRUE(kept_turning) << worst_ms << " ms";
  EXPECT_EQ(chart->series_count(), 6);  // 2 emotions × 3 components
  EXPECT_GT(chart->point_count(), 6);
  for (const char* emotion : {"neutral", "happy"}) {
    const fs::path file = session / "models" / (std::string(emotion) + ".json");
    ASSERT_TRUE(fs::exists(file)) << file;
    const train::Model model = train::LoadModel(file);
    EXPECT_EQ(model.emotion, emotion);
    ASSERT_EQ(model.pca.count(), 3);
    for (int k = 0; k < 3; ++k) {
      // The chart holds exactly the model's curves: every iteration arrived, in order, unchanged.
      const RmseChart::Series* s = chart->series(emotion, k);
      ASSERT_TRUE(s) << emotion << " " << k;
      const auto& curve = model.components[k].curve;
      ASSERT_EQ(s->points.size(), curve.size()) << emotion << " " << k;
      EXPECT_LE(model.components[k].iterations, 5);
      for (std::size_t i = 0; i < curve.size(); ++i) {
        EXPECT_EQ(s->points[i].iteration, curve[i].iteration);
        EXPECT_DOUBLE_EQ(s->points[i].train, curve[i].train_rmse);
        EXPECT_DOUBLE_EQ(s->points[i].heldout, curve[i].heldout_rmse);
        EXPECT_GT(s->points[i].heldout, 0.0);
      }
      EXPECT_TRUE(s->finished);
      EXPECT_EQ(s->kept_iteration, model.components[k].best_iteration);
    }
  }
  EXPECT_EQ(panel->synth_emotion_box()->count(), 2);
  SaveWindowShot(window, "training_curves");

  // A sentence the corpus does not have: the synthesised face alone, every frame of it.
  const train::Model happy = train::LoadModel(session / "models" / "happy.json");
  const std::string new_text = panel->text_box()->text().toStdString();
  const auto spoken = train::SpeakText(happy, new_text, core::SpeechOptions{}, core::VisemeMap::Default());
  panel->synth_emotion_box()->setCurrentText("happy");
  ASSERT_TRUE(WaitForJob(panel->Synthesise(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  StudioContext* context = window.context();
  ASSERT_TRUE(context->take());
  EXPECT_TRUE(context->take()->synthetic);
  EXPECT_TRUE(panel->last_synthesis().recorded_take.isEmpty());
  EXPECT_EQ(context->take()->frames(), spoken.frames);
  EXPECT_EQ(panel->last_synthesis().synthesised_frames, spoken.frames);
  const int synth_markers = static_cast<int>(happy.fap_map->marker_names.size());
  EXPECT_EQ(context->take()->lab.marker_count(), synth_markers);
  EXPECT_EQ(static_cast<int>(window.marker_view()->frame_points().positions.size()), synth_markers);
  EXPECT_TRUE(fs::exists(session / "synth" / "happy.c3d"));
  EXPECT_TRUE(fs::exists(session / "synth" / "happy.wav"));
  context->SetFrame(spoken.frames / 2);
  QTest::qWait(100);
  EXPECT_EQ(window.marker_view()->frame_points().frame, spoken.frames / 2);
  const QImage shot = SaveWindowShot(window, "training_synthesis");
  const auto green = StateColor(MarkerState::kMeasured, false);
  EXPECT_GT(CountPixelsNear(shot, green[0], green[1], green[2], 40), 100);

  // Emotion blending: the same text in neutral, then happy blended with neutral at 0.25 — the
  // markers (affine in the FAPs, one FAP map for both) are 0.75·happy + 0.25·neutral.
  EXPECT_FALSE(panel->blend_weight_box()->isEnabled());  // "none" chosen
  panel->synth_emotion_box()->setCurrentText("neutral");
  ASSERT_TRUE(WaitForJob(panel->Synthesise(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  panel->synth_emotion_box()->setCurrentText("happy");
  panel->blend_emotion_box()->setCurrentText("neutral");
  EXPECT_TRUE(panel->blend_weight_box()->isEnabled());
  panel->blend_weight_box()->setValue(0.25);
  ASSERT_TRUE(WaitForJob(panel->Synthesise(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_EQ(panel->last_synthesis().emotion, "happy+neutral");
  EXPECT_DOUBLE_EQ(panel->last_synthesis().blend_weight, 0.25);
  EXPECT_EQ(context->take()->frames(), spoken.frames);
  {
    const core::Take happy_take = io::ReadC3d(session / "synth" / "happy.c3d");
    const core::Take neutral_take = io::ReadC3d(session / "synth" / "neutral.c3d");
    const core::Take blend_take = io::ReadC3d(session / "synth" / "happy+neutral.c3d");
    ASSERT_EQ(blend_take.positions.rows(), happy_take.positions.rows());
    ASSERT_EQ(blend_take.positions.cols(), happy_take.positions.cols());
    EXPECT_GT((happy_take.positions - neutral_take.positions).cwiseAbs().maxCoeff(), 0.05f);  // they differ
    const Eigen::MatrixXf expected = 0.75f * happy_take.positions + 0.25f * neutral_take.positions;
    EXPECT_LT((blend_take.positions - expected).cwiseAbs().maxCoeff(), 1e-3f);
  }
  panel->blend_emotion_box()->setCurrentText("none");

  // A sentence of the corpus: beside its recorded happy take, speech starts lined up.
  const prep::Corpus corpus = prep::ReadCorpus(session / "corpus.h5", {.markers = true, .emotion = std::string("happy")});
  const prep::CorpusUtterance& recorded = corpus.utterances.front();
  panel->text_box()->setText(QString::fromStdString(recorded.text));
  const auto spoken2 = train::SpeakText(happy, recorded.text, core::SpeechOptions{}, core::VisemeMap::Default());
  ASSERT_TRUE(WaitForJob(panel->Synthesise(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const auto& info = panel->last_synthesis();
  EXPECT_EQ(info.recorded_take.toStdString(), recorded.id);
  EXPECT_EQ(info.synthesised_frames, spoken2.frames);
  const std::int64_t shift = std::llround((spoken2.lead_s - SpeechStart(recorded)) * happy.fps);
  EXPECT_EQ(context->take()->frames(), std::max(spoken2.frames, recorded.frames() + shift));
  const int all_markers = synth_markers + static_cast<int>(corpus.marker_names.size());
  ASSERT_EQ(context->take()->lab.marker_count(), all_markers);
  EXPECT_EQ(static_cast<int>(window.marker_view()->frame_points().positions.size()), all_markers);
  // A recorded marker is shown where the corpus has it, moved 170 mm along x.
  const int m = context->take()->lab.FindMarker(std::string(kRecordedPrefix) + corpus.marker_names[0]);
  ASSERT_GE(m, 0);
  const std::int64_t r = recorded.frames() / 2;
  context->SetFrame(r + shift);
  QTest::qWait(50);
  const Eigen::Vector3f shown = window.marker_view()->frame_points().positions[m];
  if (std::isfinite(recorded.markers(r, 0))) {
    EXPECT_NEAR(shown.x(), recorded.markers(r, 0) + 170.0f, 1e-3);
    EXPECT_NEAR(shown.y(), recorded.markers(r, 1), 1e-3);
    EXPECT_NEAR(shown.z(), recorded.markers(r, 2), 1e-3);
  }
  SaveWindowShot(window, "training_beside_recorded");
  EXPECT_TRUE(TakeRecentErrors().isEmpty());
}

}  // namespace
}  // namespace facecap::test

// The face view beside the 3D view (issue 15): the open take's recorded FAPs on the talking head,
// frame by frame as the timeline's clock plays them; a .fap file played as a take with its sound,
// and one added beside it; a synthesis beside its recording and every emotion of one sentence side
// by side — checked on the deformed vertices (FaceDeformer's output for the stream's FAPs) and on
// the pixels (the mouth darker when the jaw opens, lip corners that differ between emotions).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QTest>

#include "core/audio_track.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/fap_file.h"
#include "core/io/file_util.h"
#include "core/mpeg4/fap_table.h"
#include "face/face_deformer.h"
#include "prep/corpus_reader.h"
#include "prep/fap_stage.h"
#include "prep/head_frame.h"
#include "prep/pipeline.h"
#include "render/fap_playback.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "training/model.h"
#include "training/synthesis_output.h"
#include "training/trainer.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/face_view.h"
#include "viewer/main_window.h"
#include "viewer/marker_view.h"
#include "viewer/playback_clock.h"
#include "viewer/studio_context.h"
#include "viewer/timeline_panel.h"
#include "viewer/training_panel.h"
#include "viewer/vtk_gl_widget.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

// A prepared session (corpus.h5) with trained neutral and happy models, made once for the suite.
class StudioFace : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    session_ = SimulateSession(dir_->path() / "session", 4, {Emotion::kNeutral, Emotion::kHappy}, 1515);
    prep::PrepOptions prep_options;
    prep_options.export_split.test_sentences_per_emotion = 1;
    const prep::PrepReport prepared = prep::RunPrep(session_, prep_options);
    for (const auto& take : prepared.takes) ASSERT_TRUE(take.ok) << take.id << ": " << take.error;
    train::TrainOptions options;
    options.pca.components = 4;
    options.fit.max_iterations = 8;
    const auto models = train::TrainModels(prep::ReadCorpus(session_ / "corpus.h5"), options);
    fs::create_directories(session_ / "models");
    for (const auto& model : models) train::SaveModel(model, session_ / "models" / (model.emotion + ".json"));
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
  static fs::path session_;
};
TempDir* StudioFace::dir_ = nullptr;
fs::path StudioFace::session_;

// The FAPs prep computes for `take` (head frame, then F = F0 + U⁻¹M(X − X0)): what the face must show.
Eigen::MatrixXd PrepFaps(const fs::path& session, const std::string& take_id) {
  const prep::SessionContext context = prep::LoadSessionContext(session);
  prep::PrepTake take = prep::LoadPrepTake(context, take_id, /*unlabelled=*/false);
  prep::RunHeadFrame(take, context, {});
  prep::RunFaps(take, context, {});
  return take.faps;
}

face::FapValues Row(const Eigen::MatrixXd& faps, Eigen::Index f) {
  face::FapValues values = face::FapValues::Zero();
  const std::vector<int> ids = core::MarkerFapIds();
  for (std::size_t k = 0; k < ids.size(); ++k) values[ids[k] - 1] = faps(f, static_cast<Eigen::Index>(k));
  return values;
}

// Mean brightness (0..255, mean of R, G, B) of `image` inside `box`.
double MeanBrightness(const QImage& image, const QRect& box) {
  double sum = 0;
  int n = 0;
  for (int y = box.top(); y <= box.bottom(); ++y)
    for (int x = box.left(); x <= box.right(); ++x) {
      if (!image.rect().contains(x, y)) continue;
      const QRgb c = image.pixel(x, y);
      sum += (qRed(c) + qGreen(c) + qBlue(c)) / 3.0;
      ++n;
    }
  return n ? sum / n : -1.0;
}

QRect BoxAround(const QPointF& centre, int half_width, int half_height) {
  return QRect(static_cast<int>(std::lround(centre.x())) - half_width, static_cast<int>(std::lround(centre.y())) - half_height,
               2 * half_width + 1, 2 * half_height + 1);
}

Eigen::Vector3d Vertex(const Eigen::Matrix3Xf& vertices, int v) { return vertices.col(v).cast<double>(); }

TEST_F(StudioFace, RecordedTakePlaysFrameByFrameWithTheTimelineAndOpensTheMouth) {
  auto window = ShownWindow();
  const std::string take_id = "s001-neutral-1";
  ASSERT_TRUE(OpenSessionAndTake(*window, session_, take_id));
  FaceView* view = window->face_view();
  ASSERT_TRUE(view) << "built with the renderer";
  ASSERT_TRUE(WaitUntil([&] { return view->track_count() == 1; })) << view->info()->text().toStdString();
  EXPECT_TRUE(WaitUntil([&] { return view->isVisible(); }, 5000));
  EXPECT_EQ(view->track(0).label, "recorded " + take_id);
  StudioContext* context = window->context();
  const Eigen::MatrixXd faps = PrepFaps(session_, take_id);
  ASSERT_EQ(faps.rows(), context->take()->frames());
  EXPECT_DOUBLE_EQ(view->track(0).faps.fps, context->take()->rate_hz());
  const face::FaceDeformer* deformer = view->deformer();
  ASSERT_TRUE(deformer);

  // Frame by frame: what the view shows is FaceDeformer's output for prep's FAPs at that frame.
  Eigen::Index open_frame = -1, closed_frame = -1;
  for (Eigen::Index f = 0; f < faps.rows(); ++f) {
    if (!faps.row(f).allFinite()) continue;
    if (open_frame < 0 || faps(f, 0) > faps(open_frame, 0)) open_frame = f;
    if (closed_frame < 0 || std::abs(faps(f, 0)) < std::abs(faps(closed_frame, 0))) closed_frame = f;
  }
  ASSERT_GE(open_frame, 0);
  std::printf("open_jaw: %.0f FAPU at frame %lld, %.0f at frame %lld\n", faps(open_frame, 0),
              static_cast<long long>(open_frame), faps(closed_frame, 0), static_cast<long long>(closed_frame));
  ASSERT_GT(faps(open_frame, 0), 250.0) << "speech opens the jaw";
  int compared = 0;
  for (Eigen::Index f : {closed_frame, open_frame, Eigen::Index{10}, faps.rows() / 2, faps.rows() - 1}) {
    if (!faps.row(f).allFinite()) continue;
    context->SetFrame(f);
    ASSERT_EQ(view->shown_frame(0), f);
    const Eigen::Matrix3Xf expected = deformer->Deform(Row(faps, f));
    EXPECT_LT((view->shown_vertices(0) - expected).cwiseAbs().maxCoeff(), 1e-4f) << "frame " << f;
    ++compared;
  }
  EXPECT_GE(compared, 3);

  // Pixels: between the inner lips (2.2 above, 2.3 below) the open mouth shows its dark cavity.
  const int upper = deformer->rig().FeaturePointVertex("2.2"), lower = deformer->rig().FeaturePointVertex("2.3");
  ASSERT_TRUE(upper >= 0 && lower >= 0);
  context->SetFrame(open_frame);
  QImage open_image = view->gl_widget()->grabFramebuffer();
  const Eigen::Vector3d gap_centre = 0.5 * (Vertex(view->shown_vertices(0), upper) + Vertex(view->shown_vertices(0), lower));
  const QPointF top = view->PixelOf(0, Vertex(view->shown_vertices(0), upper));
  const QPointF bottom = view->PixelOf(0, Vertex(view->shown_vertices(0), lower));
  const QRect mouth = BoxAround(view->PixelOf(0, gap_centre), 4, std::max(1, static_cast<int>(0.25 * (bottom.y() - top.y()))));
  EXPECT_TRUE(view->CellRect(0).contains(mouth));
  context->SetFrame(closed_frame);
  QImage closed_image = view->gl_widget()->grabFramebuffer();
  const double open_brightness = MeanBrightness(open_image, mouth), closed_brightness = MeanBrightness(closed_image, mouth);
  std::printf("mouth box %dx%d: brightness %.1f open, %.1f closed (lip gap %.1f px)\n", mouth.width(), mouth.height(),
              open_brightness, closed_brightness, bottom.y() - top.y());
  EXPECT_GT(bottom.y() - top.y(), 6.0) << "the lips part by several pixels";
  EXPECT_LT(open_brightness, closed_brightness - 30.0);
  SaveWindowShot(*window, "face_recorded");

  // Playing: the timeline's clock moves the context's frame and the face follows it.
  context->SetFrame(0);
  window->timeline()->Play();
  ASSERT_TRUE(WaitUntil([&] { return context->frame() > 40; }, 30000));
  window->timeline()->Pause();
  EXPECT_EQ(view->shown_frame(0), context->frame());
  const Eigen::Matrix3Xf expected = deformer->Deform(render::FapPlayback(view->track(0).faps).Frame(context->frame()));
  EXPECT_LT((view->shown_vertices(0) - expected).cwiseAbs().maxCoeff(), 1e-4f);

  // Another take replaces the face with its own recording.
  QSignalSpy changed(view, &FaceView::TracksChanged);
  context->OpenTake("s001-happy-1");
  ASSERT_TRUE(WaitUntil([&] { return view->track_count() == 1 && view->track(0).label == "recorded s001-happy-1"; }));
  EXPECT_TRUE(TakeRecentErrors().isEmpty()) << TakeRecentErrors().join("; ").toStdString();
}

TEST_F(StudioFace, FapFilePlaysAsATakeWithItsSoundAndAnotherBesideIt) {
  TempDir dir;
  // 25 fps (not the sessions' 60 Hz): open_jaw and the lip corners on a slow wave.
  core::FapSequence faps(50, 25.0);
  for (std::int64_t f = 0; f < 50; ++f) {
    faps.Set(f, 3, std::round(400.0 * (0.5 - 0.5 * std::cos(2 * M_PI * f / 50.0))));
    faps.Set(f, 12, 120.0);
  }
  const fs::path fap_file = dir / "wave.fap";
  io::WriteFap(faps, fap_file);
  core::AudioTrack sound;
  sound.rate_hz = 16000;
  sound.samples.setZero(32000, 1);
  for (Eigen::Index i = 0; i < sound.samples.rows(); ++i) sound.samples(i, 0) = 0.3f * std::sin(2 * M_PI * 220 * i / 16000.0);
  io::WriteAudio(sound, dir / "wave.wav");

  auto window = ShownWindow();
  FaceView* view = window->face_view();
  ASSERT_TRUE(view);
  ASSERT_TRUE(view->OpenFapFile(fap_file)) << TakeRecentErrors().join("; ").toStdString();
  StudioContext* context = window->context();
  ASSERT_TRUE(context->take());
  EXPECT_TRUE(context->take()->synthetic);
  EXPECT_EQ(context->take()->frames(), 50);
  EXPECT_DOUBLE_EQ(context->take()->rate_hz(), 25.0);
  ASSERT_TRUE(context->audio());
  EXPECT_NEAR(context->audio()->duration_s, 2.0, 1e-9);
  ASSERT_EQ(view->track_count(), 1);
  EXPECT_EQ(view->track(0).label, "wave.fap");
  const face::FaceDeformer* deformer = view->deformer();
  // The stand-in take's markers are the face's feature points as the stream moves them.
  const int chin = context->take()->lab.FindMarker("fp 2.1");
  ASSERT_GE(chin, 0);
  for (std::int64_t f : {0, 12, 25, 49}) {
    context->SetFrame(f);
    const Eigen::Matrix3Xf expected = deformer->Deform(face::FapValuesOf(faps, f));
    EXPECT_LT((view->shown_vertices(0) - expected).cwiseAbs().maxCoeff(), 1e-4f) << f;
    EXPECT_LT((context->take()->lab.Position(f, chin) - expected.col(deformer->rig().FeaturePointVertex("2.1"))).norm(), 1e-4f);
  }

  // A second stream beside it, on the same time line: its frame at the take's time.
  core::FapSequence other(100, 50.0);
  for (std::int64_t f = 0; f < 100; ++f) other.Set(f, 3, 10.0 * f);
  io::WriteFap(other, dir / "ramp.fap");
  view->AddTrack(ReadFapTrack(dir / "ramp.fap"));
  ASSERT_EQ(view->track_count(), 2);
  context->SetFrame(20);  // 0.8 s: frame 40 at 50 fps
  EXPECT_EQ(view->shown_frame(0), 20);
  EXPECT_EQ(view->shown_frame(1), 40);
  EXPECT_LT((view->shown_vertices(1) - deformer->Deform(face::FapValuesOf(other, 40))).cwiseAbs().maxCoeff(), 1e-4f);
  EXPECT_FALSE(view->CellRect(0).intersects(view->CellRect(1)));
  EXPECT_TRUE(TakeRecentErrors().isEmpty()) << TakeRecentErrors().join("; ").toStdString();

  // A broken file is refused naming it; the view keeps what it shows.
  io::WriteFileAtomically(dir / "broken.fap", "2.1 broken 25 3\n1 1 1\n");
  EXPECT_FALSE(view->OpenFapFile(dir / "broken.fap"));
  EXPECT_TRUE(TakeRecentErrors().join(" ").contains("broken.fap"));
  EXPECT_EQ(view->track_count(), 2);
}

TEST_F(StudioFace, SynthesisBesideItsRecordingAndEveryEmotionSideBySide) {
  auto window = ShownWindow();
  StudioContext* context = window->context();
  ASSERT_TRUE(context->OpenSession(session_));
  ASSERT_TRUE(window->ShowPanel("training"));
  TrainingPanel* panel = window->training();
  panel->ReloadModels();
  ASSERT_EQ(panel->synth_emotion_box()->count(), 2);
  FaceView* view = window->face_view();
  ASSERT_TRUE(view);

  // A corpus sentence: the synthesis and the recording side by side, both starting to speak together.
  const prep::Corpus corpus = prep::ReadCorpus(session_ / "corpus.h5", {.markers = false, .emotion = std::nullopt});
  const prep::CorpusUtterance* recorded = nullptr;
  for (const auto& u : corpus.utterances)
    if (u.emotion == "happy") recorded = &u;
  ASSERT_TRUE(recorded);
  panel->text_box()->setText(QString::fromStdString(recorded->text));
  panel->synth_emotion_box()->setCurrentText("happy");
  bool ok = false;
  ASSERT_TRUE(WaitForJob(panel->Synthesise(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  ASSERT_EQ(view->track_count(), 2);
  EXPECT_EQ(view->track(0).label, "synthesised happy");
  const fs::path first_markers_file = panel->last_synthesis().markers_file;
  EXPECT_EQ(view->track(1).label, "recorded " + panel->last_synthesis().recorded_take.toStdString());
  EXPECT_EQ(view->track(0).faps.frame_count(), panel->last_synthesis().synthesised_frames);
  const prep::CorpusUtterance* shown = nullptr;
  for (const auto& u : corpus.utterances)
    if (u.id == panel->last_synthesis().recorded_take.toStdString()) shown = &u;
  ASSERT_TRUE(shown);
  EXPECT_EQ(view->track(1).faps.frame_count(), shown->frames());
  // Recorded frame r is on screen at take frame r + shift (BuildSynthesisTake's shift).
  const std::int64_t f = context->take()->frames() / 2;
  context->SetFrame(f);
  const std::int64_t r = view->shown_frame(1);
  EXPECT_NEAR(view->track(1).start_s * context->take()->rate_hz() + static_cast<double>(r), static_cast<double>(f), 1e-6);
  const face::FaceDeformer* deformer = view->deformer();
  face::FapValues recorded_row = face::FapValues::Zero();
  for (std::size_t k = 0; k < corpus.fap_ids.size(); ++k) recorded_row[corpus.fap_ids[k] - 1] = shown->faps(r, static_cast<Eigen::Index>(k));
  if (recorded_row.allFinite()) {
    EXPECT_LT((view->shown_vertices(1) - deformer->Deform(recorded_row)).cwiseAbs().maxCoeff(), 1e-4f);
  }
  EXPECT_TRUE(WaitUntil([&] { return view->isVisible(); }, 5000));
  QTest::qWait(50);
  SaveWindowShot(*window, "face_beside_recording");
  // Faces taken away (their cells kept, not drawn) leave the 3D view's markers drawn: the GL
  // objects of one view must not be released in the other's context.
  const int green_before = CountPixelsNear(window->marker_view()->gl_widget()->grabFramebuffer(), 60, 220, 90, 40);
  view->SetTracks({});
  QTest::qWait(50);
  const int green_after = CountPixelsNear(window->marker_view()->gl_widget()->grabFramebuffer(), 60, 220, 90, 40);
  std::printf("3D view marker pixels: %d with the faces, %d after they were cleared\n", green_before, green_after);
  EXPECT_GT(green_before, 200);
  EXPECT_GT(green_after, green_before / 2);

  // Every emotion of one sentence: one face each, the chosen emotion's take on the time line.
  panel->text_box()->setText(QString::fromUtf8("Min moster bakade en stor tårta till hela familjen i lördags."));
  ASSERT_TRUE(panel->every_emotion_button()->isEnabled());
  ASSERT_TRUE(WaitForJob(panel->Synthesise(/*every_emotion=*/true), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  ASSERT_EQ(view->track_count(), 2);
  EXPECT_EQ(view->track(0).label, "happy");
  EXPECT_EQ(view->track(1).label, "neutral");
  // A second happy synthesis in this session: a new name, the first one's files kept.
  EXPECT_EQ(context->take()->id, "synth:" + panel->last_synthesis().markers_file.stem().string());
  EXPECT_NE(panel->last_synthesis().markers_file, first_markers_file);
  EXPECT_TRUE(fs::exists(first_markers_file));
  EXPECT_TRUE(WaitUntil([&] { return view->isVisible(); }, 5000));
  QTest::qWait(50);
  // The moment the happy face is furthest from the neutral one at its lip corner (8.3).
  const int corner = deformer->rig().FeaturePointVertex("8.3");
  const render::FapPlayback happy_play(view->track(0).faps), neutral_play(view->track(1).faps);
  std::int64_t best = 0;
  double best_distance = -1;
  for (std::int64_t k = 0; k < context->take()->frames(); ++k) {
    const double t = k / context->take()->rate_hz();
    const double d = (deformer->Deform(happy_play.Frame(happy_play.FrameAt(t))).col(corner) -
                      deformer->Deform(neutral_play.Frame(neutral_play.FrameAt(t))).col(corner)).norm();
    if (d > best_distance) best_distance = d, best = k;
  }
  context->SetFrame(best);
  std::printf("lip corner 8.3: happy and neutral %.2f mm apart at frame %lld\n", best_distance, static_cast<long long>(best));
  EXPECT_GT(best_distance, 1.0);
  for (int cell = 0; cell < 2; ++cell) {
    const render::FapPlayback& play = cell == 0 ? happy_play : neutral_play;
    EXPECT_LT((view->shown_vertices(cell) - deformer->Deform(play.Frame(view->shown_frame(cell)))).cwiseAbs().maxCoeff(), 1e-4f);
  }
  const QImage image = view->gl_widget()->grabFramebuffer();
  const QRect a = view->CellRect(0), b = view->CellRect(1);
  EXPECT_FALSE(a.intersects(b));
  EXPECT_EQ(a.size(), b.size());
  // The same place in both cells (the cameras frame the neutral face alike): around the corners.
  double difference = 0;
  for (const char* fp : {"8.3", "8.4"}) {
    const Eigen::Vector3d neutral_corner = deformer->neutral().col(deformer->rig().FeaturePointVertex(fp)).cast<double>();
    const QPointF in_a = view->PixelOf(0, neutral_corner), in_b = view->PixelOf(1, neutral_corner);
    EXPECT_NEAR(in_a.x() - a.left(), in_b.x() - b.left(), 1.0);
    EXPECT_NEAR(in_a.y() - a.top(), in_b.y() - b.top(), 1.0);
    const QRect box_a = BoxAround(in_a, 6, 6), box_b = BoxAround(in_b, 6, 6);
    for (int dy = 0; dy < box_a.height(); ++dy)
      for (int dx = 0; dx < box_a.width(); ++dx) {
        const QRgb pa = image.pixel(box_a.left() + dx, box_a.top() + dy), pb = image.pixel(box_b.left() + dx, box_b.top() + dy);
        difference += std::abs(qRed(pa) - qRed(pb)) + std::abs(qGreen(pa) - qGreen(pb)) + std::abs(qBlue(pa) - qBlue(pb));
      }
  }
  const double mean_difference = difference / (2 * 13 * 13 * 3);
  std::printf("lip-corner boxes: mean channel difference %.1f between happy and neutral\n", mean_difference);
  EXPECT_GT(mean_difference, 4.0);
  SaveWindowShot(*window, "face_every_emotion");
  EXPECT_GT(CountPixelsNear(window->marker_view()->gl_widget()->grabFramebuffer(), 60, 220, 90, 40), 200)
      << "the 3D view still draws the synthesised markers";
  EXPECT_TRUE(TakeRecentErrors().isEmpty()) << TakeRecentErrors().join("; ").toStdString();
}

// Models trained elsewhere: a folder the user picks feeds the synthesis list, and going back
// shows the session's own. Syntheses never overwrite earlier ones.
TEST_F(StudioFace, ModelsFromAnotherFolderAndSynthesesThatDoNotOverwrite) {
  auto window = ShownWindow();
  StudioContext* context = window->context();
  ASSERT_TRUE(context->OpenSession(session_));
  ASSERT_TRUE(window->ShowPanel("training"));
  TrainingPanel* panel = window->training();
  panel->ReloadModels();
  ASSERT_EQ(panel->synth_emotion_box()->count(), 2);
  const TempDir elsewhere;
  fs::copy_file(session_ / "models" / "happy.json", elsewhere / "happy.json");
  panel->SetModelsFolder(elsewhere.path());
  EXPECT_EQ(panel->synthesis_models_dir(), elsewhere.path());
  ASSERT_EQ(panel->synth_emotion_box()->count(), 1);
  EXPECT_EQ(panel->synth_emotion_box()->itemText(0), "happy");
  EXPECT_FALSE(panel->every_emotion_button()->isEnabled());  // one model: no grid

  const fs::path synth = session_ / "synth";
  const std::map<std::string, std::string> before = fs::is_directory(synth) ? FileSnapshot(synth) : std::map<std::string, std::string>{};
  panel->text_box()->setText(QString::fromUtf8("Vi åkte till sjön i går."));
  bool ok = false;
  ASSERT_TRUE(WaitForJob(panel->Synthesise(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const fs::path first = panel->last_synthesis().markers_file;
  ASSERT_TRUE(WaitForJob(panel->Synthesise(), &ok));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const fs::path second = panel->last_synthesis().markers_file;
  EXPECT_NE(first, second);
  EXPECT_EQ(first.parent_path(), synth);
  const std::string next = train::FreshSynthesisStem(synth, "happy");  // both names are taken now
  EXPECT_NE(next, first.stem().string());
  EXPECT_NE(next, second.stem().string());
  for (const fs::path& made : {first, second})
    for (const char* extension : {".c3d", ".wav", ".TextGrid", ".fap"})
      EXPECT_TRUE(fs::exists(fs::path(made).replace_extension(extension))) << made << extension;
  // Every file that was there before is still there, byte for byte.
  const auto after = FileSnapshot(synth);
  for (const auto& [name, bytes] : before) {
    ASSERT_TRUE(after.count(name)) << name << " was removed";
    EXPECT_EQ(after.at(name), bytes) << name << " was overwritten";
  }
  EXPECT_EQ(after.size(), before.size() + 8);
  // The same text, the same model: the two syntheses are the same markers under two names.
  EXPECT_EQ(io::ReadC3d(first).positions, io::ReadC3d(second).positions);

  panel->SetModelsFolder({});
  EXPECT_EQ(panel->synthesis_models_dir(), session_ / "models");
  EXPECT_EQ(panel->synth_emotion_box()->count(), 2);
  EXPECT_TRUE(TakeRecentErrors().isEmpty());
}

}  // namespace
}  // namespace facecap::test

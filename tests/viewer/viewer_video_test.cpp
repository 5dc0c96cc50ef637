// The studio's video export of the 3D view (issue 19): H.264 with the take's speech as AAC through
// render::VideoWriter, read back by decoding every packet (render::ProbeVideo); the selected
// marker's halo only when asked for; a cancelled export leaves nothing; the sound is the take's
// speech under the exported frames.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <QImage>
#include <QTest>

#include "render/video_probe.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/marker_scene.h"
#include "viewer/marker_view.h"
#include "viewer/studio_context.h"
#include "viewer/video_export.h"
#include "viewer/waveform.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

QString S(const fs::path& p) { return QString::fromStdString(p.string()); }

QImage ToQImage(const render::RgbImage& rgb) {
  QImage image(rgb.width, rgb.height, QImage::Format_RGB888);
  for (int y = 0; y < rgb.height; ++y) std::copy_n(rgb.Pixel(0, y), 3 * static_cast<std::size_t>(rgb.width), image.scanLine(y));
  return image;
}

int GreenPixels(const QImage& image) {
  const auto c = StateColor(MarkerState::kMeasured, false);
  return CountPixelsNear(image, c[0], c[1], c[2], 40);
}
int HaloPixels(const QImage& image) { return CountPixelsNear(image, kSelectedColor[0], kSelectedColor[1], kSelectedColor[2], 40); }

struct Exported {
  bool ok = false;
  QString error;
  int progress = 0;
};
Exported RunExport(VideoExport* video) {
  Exported result;
  bool done = false;
  QObject::connect(video, &VideoExport::Progress, [&](double) { ++result.progress; });
  QObject::connect(video, &VideoExport::Finished, [&](bool ok, const QString& error) {
    done = true;
    result.ok = ok;
    result.error = error;
  });
  EXPECT_TRUE(WaitUntil([&] { return done; }, 180000));
  return result;
}

TEST(StudioVideo, SpeechUnderTheFramesAndPacing) {
  SpeechPcm speech;
  speech.rate_hz = 1000.0;
  speech.start_s = -0.5;  // the recording began half a second before frame 0
  for (int i = 0; i < 2000; ++i) speech.samples.push_back(static_cast<std::int16_t>(i));
  // Frames 30..89 at 60 Hz = take time 0.5..1.5 s = samples 1000..1999.
  const std::vector<float> cut = SpeechForFrames(speech, 30, 60, 60.0);
  ASSERT_EQ(cut.size(), 1000u);
  EXPECT_FLOAT_EQ(cut.front(), 1000.0f / 32768.0f);
  EXPECT_FLOAT_EQ(cut.back(), 1999.0f / 32768.0f);
  // Past the recording's end: silence, not a shorter track.
  const std::vector<float> beyond = SpeechForFrames(speech, 60, 60, 60.0);
  ASSERT_EQ(beyond.size(), 1000u);
  EXPECT_FLOAT_EQ(beyond[499], 1999.0f / 32768.0f);
  EXPECT_EQ(beyond[500], 0.0f);
  // Before its start: silence first.
  speech.start_s = 0.25;
  const std::vector<float> early = SpeechForFrames(speech, 0, 30, 60.0);
  EXPECT_EQ(early[249], 0.0f);
  EXPECT_FLOAT_EQ(early[250], 0.0f / 32768.0f);
  EXPECT_FLOAT_EQ(early[251], 1.0f / 32768.0f);

  EXPECT_EQ(PaceForRate(60.0).step, 1);
  EXPECT_DOUBLE_EQ(PaceForRate(240.0).fps, 240.0);
  EXPECT_EQ(PaceForRate(480.0).step, 2);
  EXPECT_EQ(PaceForRate(250.0).step, 2);
  EXPECT_DOUBLE_EQ(PaceForRate(250.0).fps, 125.0);
}

TEST(StudioVideo, ExportsOneSecondWithItsSoundAndWithoutTheHalo) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 1, {Emotion::kHappy}, 82);
  MainWindow window;
  window.resize(1100, 760);
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  ASSERT_TRUE(OpenSessionAndTake(window, session, "s001-happy-1"));
  TakeRecentErrors();
  ASSERT_NE(window.context()->audio(), nullptr);
  const double rate = window.context()->take()->rate_hz();
  const auto frames = static_cast<qint64>(std::lround(rate));  // 1 s
  EXPECT_EQ(window.ExportVideo(S(dir / "take.avi"), 0, frames), nullptr);  // .mp4/.mov/.mkv only
  const QStringList refused = TakeRecentErrors();
  ASSERT_EQ(refused.size(), 1);
  EXPECT_TRUE(refused[0].contains("take.avi") && refused[0].contains(".mp4")) << refused[0].toStdString();

  // A marker selected as the user works: the view shows its halo, the video does not.
  window.context()->SetFrame(100);
  window.context()->SelectMarker(3);
  const QImage on_screen = window.findChild<MarkerView*>()->RenderFrame(100, true);
  ASSERT_GT(HaloPixels(on_screen), 20) << "the view's own render must show the halo";
  const fs::path mp4 = dir / "out" / "take.mp4";
  VideoExport* video = window.ExportVideo(S(mp4), 30, frames);
  ASSERT_TRUE(video);
  EXPECT_TRUE(video->has_audio());
  const QSize size = video->frame_size();
  EXPECT_EQ(video->frame_count(), frames);
  const Exported done = RunExport(video);
  ASSERT_TRUE(done.ok) << done.error.toStdString() << " " << TakeRecentErrors().join("; ").toStdString();
  EXPECT_GT(done.progress, 0);
  EXPECT_EQ(window.context()->frame(), 100);  // the view is back where it was
  EXPECT_EQ(window.context()->selected_marker(), 3);

  std::vector<QImage> pictures;
  const render::VideoInfo info = render::ProbeVideo(mp4, [&](std::int64_t, const render::RgbImage& rgb) { pictures.push_back(ToQImage(rgb)); });
  EXPECT_EQ(info.frames, frames);
  EXPECT_EQ(info.width, size.width());
  EXPECT_EQ(info.height, size.height());
  EXPECT_NEAR(info.fps, rate, 0.01);
  ASSERT_TRUE(info.has_audio);
  EXPECT_EQ(info.audio_codec, "aac");
  EXPECT_NEAR(info.audio_duration_s, info.video_duration_s, 1.0 / rate);
  ASSERT_EQ(static_cast<qint64>(pictures.size()), frames);
  // The face (marker green) and it moves; no frame shows the halo.
  EXPECT_GT(GreenPixels(pictures.front()), 200);
  int most_halo = 0, differing = 0;
  for (std::size_t i = 0; i < pictures.size(); ++i) {
    most_halo = std::max(most_halo, HaloPixels(pictures[i]));
    if (i > 0) differing += pictures[i] != pictures[i - 1];
  }
  std::printf("video %dx%d, %zu frames, audio %.3f s vs video %.3f s, halo pixels at most %d (on screen %d)\n",
              info.width, info.height, pictures.size(), info.audio_duration_s, info.video_duration_s, most_halo,
              HaloPixels(on_screen));
  EXPECT_LT(most_halo, 5);
  EXPECT_GT(differing, static_cast<int>(pictures.size()) / 2);

  // Asked for, the halo is in the video.
  VideoExport* with_halo = window.ExportVideo(S(dir / "halo.mkv"), 100, 3, /*show_selection=*/true);
  ASSERT_TRUE(with_halo);
  ASSERT_TRUE(RunExport(with_halo).ok);
  int halo = 0;
  render::ProbeVideo(dir / "halo.mkv", [&](std::int64_t, const render::RgbImage& rgb) { halo = std::max(halo, HaloPixels(ToQImage(rgb))); });
  EXPECT_GT(halo, 20);

  // Cancelled: nothing under the name asked for and nothing else in the folder.
  const fs::path cancelled_dir = dir / "cancelled";
  fs::create_directories(cancelled_dir);
  VideoExport* cancelled = window.ExportVideo(S(cancelled_dir / "cancelled.mp4"), 0, -1);
  ASSERT_TRUE(cancelled);
  cancelled->Cancel();
  const Exported stopped = RunExport(cancelled);
  EXPECT_EQ(stopped.error, "cancelled");
  EXPECT_TRUE(fs::is_empty(cancelled_dir));
  EXPECT_TRUE(TakeRecentErrors().isEmpty());
}

}  // namespace
}  // namespace facecap::test

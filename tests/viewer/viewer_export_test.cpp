// `facecap view` (the CLI opening the studio on a take file or a session, as a child process under
// the suite's xvfb) and the video export of the 3D view (MJPG .avi, read back with OpenCV).
#include <filesystem>

#include <gtest/gtest.h>
#include <QProcess>
#include <QTest>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "core/io/registry.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/marker_scene.h"
#include "viewer/marker_view.h"
#include "viewer/studio_context.h"
#include "viewer/studio_options.h"
#include "viewer/video_export.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

const fs::path kBin = fs::path(FACECAP_BINARY_DIR) / "bin";

struct ProcessRun {
  int exit_code = -1;
  std::string err;
};

ProcessRun RunFacecap(const fs::path& binary, const QStringList& args) {
  QProcess process;
  process.start(QString::fromStdString(binary.string()), args);
  ProcessRun run;
  if (!process.waitForFinished(90000)) return run;
  run.exit_code = process.exitStatus() == QProcess::NormalExit ? process.exitCode() : -2;
  run.err = process.readAllStandardError().toStdString();
  return run;
}

int GreenPixels(const QImage& image) {
  const auto c = StateColor(MarkerState::kMeasured, false);
  return CountPixelsNear(image, c[0], c[1], c[2], 40);
}

QString S(const fs::path& p) { return QString::fromStdString(p.string()); }

TEST(FacecapView, OpensATakeFileOrASessionInTheStudio) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 1, {Emotion::kHappy}, 81);
  const fs::path take_file = session / "takes" / "s001-happy-1" / "markers.c3d";
  const fs::path trc = dir / "alone.trc";
  io::WriteTake(io::ReadTake(take_file), trc);

  // A marker file on its own: the face (head frame from the paper29 layout), no session.
  const fs::path png = ScreenshotPath("facecap_view_file");
  fs::remove(png);
  ProcessRun run = RunFacecap(kBin / "facecap", {"view", S(trc), "--frame", "60", "--size", "1280x800", "--screenshot", S(png)});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  QImage image(S(png));
  ASSERT_FALSE(image.isNull());
  EXPECT_EQ(image.width(), 1280);
  EXPECT_EQ(image.height(), 800);
  const int file_green = GreenPixels(image);
  EXPECT_GT(file_green, 300);

  // A session folder with a take, and a session's own markers.c3d (opened as that take).
  for (const QStringList& args : {QStringList{"view", S(session), "--take", "s001-happy-1"}, QStringList{"view", S(take_file)}}) {
    fs::remove(png);
    run = RunFacecap(kBin / "facecap", args + QStringList{"--size", "1280x800", "--screenshot", S(png)});
    ASSERT_EQ(run.exit_code, 0) << args.join(" ").toStdString() << ": " << run.err;
    image = QImage(S(png));
    ASSERT_FALSE(image.isNull());
    EXPECT_GT(GreenPixels(image), 300) << args.join(" ").toStdString();
  }
  int code = -1;
  const auto options = ParseStudioOptions({"facecap-studio", S(take_file)}, &code);
  ASSERT_TRUE(options);
  EXPECT_EQ(options->take, "s001-happy-1");
  EXPECT_EQ(fs::path(options->session.toStdString()), fs::absolute(session).lexically_normal());
  EXPECT_TRUE(options->file.isEmpty());

  // Clear errors: a path that does not exist, a file that is not a marker file, no studio built.
  run = RunFacecap(kBin / "facecap", {"view", S(dir / "missing.c3d")});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("does not exist"), std::string::npos) << run.err;
  WriteText(dir / "bad.c3d", "not a c3d file at all");
  run = RunFacecap(kBin / "facecap", {"view", S(dir / "bad.c3d"), "--screenshot", S(dir / "bad.png")});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("bad.c3d"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir / "bad.png"));
  fs::create_directories(dir / "alone");
  fs::copy_file(kBin / "facecap", dir / "alone" / "facecap");
  run = RunFacecap(dir / "alone" / "facecap", {"view", S(session)});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("facecap-studio was not built"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("FACECAP_BUILD_VIEWER=ON"), std::string::npos) << run.err;
}

TEST(StudioVideo, ExportsOneSecondOfATakeAsMjpegAvi) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 1, {Emotion::kHappy}, 82);
  MainWindow window;
  window.resize(1100, 760);
  window.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&window));
  ASSERT_TRUE(OpenSessionAndTake(window, session, "s001-happy-1"));
  TakeRecentErrors();
  const double rate = window.context()->take()->rate_hz();
  const auto frames = static_cast<qint64>(std::lround(rate));  // 1 s
  const fs::path avi = dir / "out" / "take.avi";
  EXPECT_EQ(window.ExportVideo(S(dir / "take.mp4"), 0, frames), nullptr);  // .avi only
  EXPECT_EQ(TakeRecentErrors().size(), 1);
  window.context()->SetFrame(100);
  VideoExport* video = window.ExportVideo(S(avi), 30, frames);
  ASSERT_TRUE(video);
  const QSize size = video->frame_size();
  EXPECT_EQ(video->frame_count(), frames);
  bool done = false, ok = false;
  int progress = 0;
  QObject::connect(video, &VideoExport::Progress, [&](double) { ++progress; });
  QObject::connect(video, &VideoExport::Finished, [&](bool success, const QString&) {
    done = true;
    ok = success;
  });
  ASSERT_TRUE(WaitUntil([&] { return done; }, 120000));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_GT(progress, 0);
  EXPECT_EQ(window.context()->frame(), 100);  // the view is back where it was
  ASSERT_TRUE(fs::exists(avi));
  EXPECT_FALSE(fs::exists(dir / "out" / "take.part.avi"));

  cv::VideoCapture capture(avi.string());
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(static_cast<qint64>(capture.get(cv::CAP_PROP_FRAME_COUNT)), frames);
  EXPECT_EQ(static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH)), size.width());
  EXPECT_EQ(static_cast<int>(capture.get(cv::CAP_PROP_FRAME_HEIGHT)), size.height());
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), rate, 0.01);
  std::vector<cv::Mat> read;
  for (cv::Mat frame; capture.read(frame);) read.push_back(frame.clone());
  ASSERT_EQ(static_cast<qint64>(read.size()), frames);
  // Frames are the face (marker green present) and the face moves: first and last differ, and
  // most consecutive frames differ.
  const cv::Mat& first = read.front();
  const QImage first_image(first.data, first.cols, first.rows, static_cast<qsizetype>(first.step), QImage::Format_BGR888);
  EXPECT_GT(GreenPixels(first_image), 200);
  const double change = cv::norm(read.front(), read.back(), cv::NORM_L1) / (first.total() * 3.0);
  std::printf("video %dx%d, %zu frames, mean |first − last| %.3f grey levels\n", first.cols, first.rows, read.size(), change);
  EXPECT_GT(change, 0.05);
  int differing = 0;
  for (std::size_t i = 1; i < read.size(); ++i) differing += cv::norm(read[i - 1], read[i], cv::NORM_L1) > 0;
  EXPECT_GT(differing, static_cast<int>(read.size()) / 2);

  // Cancelled: nothing under the name asked for, no temporary file left.
  VideoExport* cancelled = window.ExportVideo(S(dir / "cancelled.avi"), 0, -1);
  ASSERT_TRUE(cancelled);
  bool cancel_done = false;
  QString cancel_error;
  QObject::connect(cancelled, &VideoExport::Finished, [&](bool, const QString& error) {
    cancel_done = true;
    cancel_error = error;
  });
  cancelled->Cancel();
  ASSERT_TRUE(WaitUntil([&] { return cancel_done; }, 30000));
  EXPECT_EQ(cancel_error, "cancelled");
  EXPECT_FALSE(fs::exists(dir / "cancelled.avi"));
  EXPECT_FALSE(fs::exists(dir / "cancelled.part.avi"));
  EXPECT_TRUE(TakeRecentErrors().isEmpty());
}

}  // namespace
}  // namespace facecap::test

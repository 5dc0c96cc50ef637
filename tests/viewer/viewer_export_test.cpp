// `facecap view` (the CLI opening the studio on a take file or a session, as a child process under
// the suite's xvfb). The video export is viewer_video_test's.
#include <filesystem>

#include <gtest/gtest.h>
#include <QProcess>
#include <QTest>

#include "core/io/registry.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/marker_scene.h"
#include "viewer/marker_view.h"
#include "viewer/studio_context.h"
#include "viewer/studio_options.h"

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

}  // namespace
}  // namespace facecap::test

#include "tests/viewer/viewer_test_support.h"

#include <algorithm>
#include <memory>

#include <gtest/gtest.h>
#include <QApplication>
#include <QSignalSpy>
#include <QTest>

#include "sim/simulator.h"
#include "tests/test_support.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/screenshot.h"
#include "viewer/studio_context.h"
#include "viewer/vtk_gl_widget.h"

namespace facecap::test {

namespace {

// The QApplication lives for the whole binary; gtest environments are set up before any test.
class QtEnvironment : public testing::Environment {
 public:
  void SetUp() override {
    viewer::SetDefaultSurfaceFormat();
    static int argc = 1;
    static char name[] = "facecap_viewer_test";
    static char* argv[] = {name, nullptr};
    app_ = std::make_unique<QApplication>(argc, argv);
    // Modal dialogs would hang a test: errors go to stderr and TakeRecentErrors().
    viewer::SetHeadlessErrors(true);
  }
  void TearDown() override { app_.reset(); }

 private:
  std::unique_ptr<QApplication> app_;
};

[[maybe_unused]] testing::Environment* const qt_environment = testing::AddGlobalTestEnvironment(new QtEnvironment);

}  // namespace

std::filesystem::path SimulateSession(const std::filesystem::path& out, int sentences, std::vector<core::Emotion> emotions,
                                      std::uint64_t salt) {
  sim::SimulationOptions options;
  options.out_dir = out;
  options.sentences = sentences;
  options.emotions = std::move(emotions);
  options.seed = Seed() + salt;
  sim::Simulate(options);
  return out;
}

bool WaitUntil(const std::function<bool()>& done, int timeout_ms) {
  return QTest::qWaitFor(done, timeout_ms);
}

std::unique_ptr<viewer::MainWindow> ShownWindow() {
  auto window = std::make_unique<viewer::MainWindow>();
  window->resize(1280, 800);
  window->show();
  EXPECT_TRUE(QTest::qWaitForWindowExposed(window.get()));
  viewer::TakeRecentErrors();
  return window;
}

bool OpenSessionAndTake(viewer::MainWindow& window, const std::filesystem::path& session, const std::string& take) {
  viewer::StudioContext* context = window.context();
  if (!context->OpenSession(session)) {
    ADD_FAILURE() << "cannot open " << session << ": " << viewer::TakeRecentErrors().join("; ").toStdString();
    return false;
  }
  QSignalSpy opened(context, &viewer::StudioContext::TakeOpened);
  QSignalSpy failed(context, &viewer::StudioContext::TakeFailed);
  context->OpenTake(take);
  if (!WaitUntil([&] { return opened.count() > 0 || failed.count() > 0; }) || opened.count() == 0) {
    ADD_FAILURE() << "take " << take << " did not open: " << viewer::TakeRecentErrors().join("; ").toStdString();
    return false;
  }
  WaitUntil([&] { return !context->head_pending(); });
  // Let layouts settle and the GL widget paint once, so projections are valid.
  WaitUntil([&] { return window.findChild<viewer::VtkGlWidget*>()->rendered(); }, 5000);
  QTest::qWait(50);
  return true;
}

std::filesystem::path ScreenshotPath(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(FACECAP_BINARY_DIR) / "viewer-screenshots";
  std::filesystem::create_directories(dir);
  return dir / (name + ".png");
}

QImage SaveWindowShot(viewer::MainWindow& window, const std::string& name) {
  const QImage image = viewer::GrabWindow(&window);
  image.save(QString::fromStdString(ScreenshotPath(name).string()), "PNG");
  return image;
}

int CountPixelsNear(const QImage& image, int r, int g, int b, int tolerance, int x, int y, int w, int h) {
  if (w == 0) {
    x = y = 0;
    w = image.width();
    h = image.height();
  }
  const int target_max = std::max({r, g, b});
  int count = 0;
  for (int yy = std::max(0, y); yy < std::min(image.height(), y + h); ++yy)
    for (int xx = std::max(0, x); xx < std::min(image.width(), x + w); ++xx) {
      const QRgb pixel = image.pixel(xx, yy);
      const int pr = qRed(pixel), pg = qGreen(pixel), pb = qBlue(pixel);
      const int pixel_max = std::max({pr, pg, pb});
      if (pixel_max < 60) continue;  // too dark to tell a colour
      const double scale = static_cast<double>(target_max) / pixel_max;
      if (std::abs(pr * scale - r) <= tolerance && std::abs(pg * scale - g) <= tolerance && std::abs(pb * scale - b) <= tolerance)
        ++count;
    }
  return count;
}

bool WaitForJob(viewer::BackgroundJob* job, bool* ok, int timeout_ms) {
  if (!job) return false;
  bool done = false, success = false;
  QObject::connect(job, &viewer::BackgroundJob::Finished, [&](bool s, const QString&) {
    done = true;
    success = s;
  });
  const bool finished = WaitUntil([&] { return done; }, timeout_ms);
  if (ok) *ok = success;
  return finished;
}

}  // namespace facecap::test

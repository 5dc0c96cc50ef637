#include "tests/viewer/viewer_test_support.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <gtest/gtest.h>
#include <QAbstractButton>
#include <QApplication>
#include <QScreen>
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
    // The studio's prompts are real modal boxes, answered by MessageBoxAnswerer. One nobody
    // answers would hang the test until ctest's timeout: after 120 polls (≥ 60 s) on the same box
    // it fails the test and closes the box instead (a guard against hangs, not a measurement).
    watchdog_.setInterval(500);
    QObject::connect(&watchdog_, &QTimer::timeout, [this] {
      QWidget* modal = QApplication::activeModalWidget();
      if (!modal || modal != watched_) {
        watched_ = modal;
        polls_ = 0;
        return;
      }
      if (++polls_ < 120) return;
      auto* box = qobject_cast<QMessageBox*>(modal);
      ADD_FAILURE() << "a modal dialog nobody answered: " << modal->objectName().toStdString() << " "
                    << (box ? box->text().toStdString() : std::string());
      modal->close();
      polls_ = 0;
    });
    watchdog_.start();
  }
  void TearDown() override {
    watchdog_.stop();
    app_.reset();
  }

 private:
  std::unique_ptr<QApplication> app_;
  QTimer watchdog_;
  QPointer<QWidget> watched_;
  int polls_ = 0;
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

MessageBoxAnswerer::MessageBoxAnswerer(QMessageBox::StandardButton button, std::string screenshot)
    : button_(button), screenshot_(std::move(screenshot)) {
  timer_.setInterval(10);
  QObject::connect(&timer_, &QTimer::timeout, [this] { Poll(); });
  timer_.start();
}

MessageBoxAnswerer::MessageBoxAnswerer(QString button_name, std::string screenshot)
    : button_name_(std::move(button_name)), screenshot_(std::move(screenshot)) {
  timer_.setInterval(10);
  QObject::connect(&timer_, &QTimer::timeout, [this] { Poll(); });
  timer_.start();
}

void MessageBoxAnswerer::Poll() {
  auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget());
  if (answered_ || !box || !box->isVisible()) return;
  QAbstractButton* target = button_ != QMessageBox::NoButton ? box->button(button_) : box->findChild<QAbstractButton*>(button_name_);
  object_name_ = box->objectName();
  text_ = box->text();
  informative_ = box->informativeText();
  buttons_.clear();
  for (QAbstractButton* b : box->buttons()) buttons_ << b->text();
  if (!screenshot_.empty()) {
    // The box alone, and the whole (virtual) screen with the box over the studio window.
    box->grab().save(QString::fromStdString(ScreenshotPath(screenshot_).string()), "PNG");
    QApplication::processEvents();
    if (QScreen* screen = QGuiApplication::primaryScreen())
      screen->grabWindow(0).save(QString::fromStdString(ScreenshotPath(screenshot_ + "_screen").string()), "PNG");
  }
  answered_ = true;
  timer_.stop();
  if (target) {
    target->click();
  } else {
    ADD_FAILURE() << "the message box \"" << text_.toStdString() << "\" has no button " << button_name_.toStdString()
                  << static_cast<int>(button_);
    box->reject();
  }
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

::testing::AssertionResult SamplesMatch(const core::Take& a, const core::Take& b) {
  if (a.frame_count() != b.frame_count() || a.marker_count() != b.marker_count())
    return ::testing::AssertionFailure() << "shape " << a.frame_count() << "×" << a.marker_count() << " vs " << b.frame_count()
                                         << "×" << b.marker_count();
  for (std::int64_t f = 0; f < a.frame_count(); ++f)
    for (int m = 0; m < a.marker_count(); ++m) {
      for (int k = 0; k < 3; ++k) {
        const float x = a.Position(f, m)[k], y = b.Position(f, m)[k];
        if (!(x == y || (std::isnan(x) && std::isnan(y))))
          return ::testing::AssertionFailure() << "frame " << f << " marker " << a.marker_names[m] << ": " << x << " vs " << y;
      }
      if (a.flags(f, m) != b.flags(f, m))
        return ::testing::AssertionFailure() << "flags at frame " << f << " marker " << a.marker_names[m] << ": "
                                             << int(a.flags(f, m)) << " vs " << int(b.flags(f, m));
    }
  return ::testing::AssertionSuccess();
}

std::map<std::string, std::string> FileSnapshot(const std::filesystem::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) files[entry.path().lexically_relative(dir).generic_string()] = ReadText(entry.path());
  return files;
}

std::string FirstTake(const std::filesystem::path& session) {
  std::vector<std::string> ids;
  for (const auto& entry : std::filesystem::directory_iterator(session / "takes"))
    ids.push_back(entry.path().filename().string());
  std::sort(ids.begin(), ids.end());
  return ids.empty() ? std::string() : ids.front();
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

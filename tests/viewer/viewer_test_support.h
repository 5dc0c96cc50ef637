#pragma once
// Shared by the viewer suites: one QApplication for the binary (created before any test, with the
// OpenGL format VTK needs), simulated sessions, waiting on the event loop and on background jobs,
// measuring UI-thread stalls, screenshots under <build>/viewer-screenshots, pixel counting.
#include <algorithm>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <QElapsedTimer>
#include <QImage>
#include <QMessageBox>
#include <QPointer>
#include <QString>
#include <QTimer>

#include <map>

#include <gtest/gtest.h>

#include "core/emotion.h"
#include "core/take.h"

namespace facecap::viewer {
class BackgroundJob;
class MainWindow;
}

namespace facecap::test {

// A small simulated session (sim::Simulate, seeded from the test seed): `sentences` prompts in
// each emotion, session audio and aligner labels as the simulator writes them.
std::filesystem::path SimulateSession(const std::filesystem::path& out, int sentences,
                                      std::vector<core::Emotion> emotions, std::uint64_t salt = 0);

// Runs the event loop until `done` or the timeout; returns done().
bool WaitUntil(const std::function<bool()>& done, int timeout_ms = 20000);

// Runs the event loop until `job` reports Finished (its success in *ok when given) or the timeout;
// returns whether it finished.
bool WaitForJob(viewer::BackgroundJob* job, bool* ok = nullptr, int timeout_ms = 120000);

// The longest time between two ticks of a 5 ms timer on the UI thread while it lives, and how long
// it has lived. KeptTurning(): no stall took half of that time. Work run on the UI thread stalls it
// for the whole of the work; a busy machine slows the work and the ticks alike, so the relative
// judgement holds there where an absolute bound in milliseconds would not (the absolute figures
// are bench_studio_stalls').
class StallMeter {
 public:
  StallMeter() {
    timer_.setTimerType(Qt::PreciseTimer);
    timer_.setInterval(5);
    QObject::connect(&timer_, &QTimer::timeout, [this] {
      worst_ms_ = std::max(worst_ms_, clock_.nsecsElapsed() / 1e6);
      clock_.restart();
    });
    clock_.start();
    lived_.start();
    timer_.start();
  }
  double worst_ms() const { return worst_ms_; }
  double lived_ms() const { return lived_.nsecsElapsed() / 1e6; }
  bool KeptTurning() const { return worst_ms_ < 0.5 * lived_ms(); }

 private:
  QTimer timer_;
  QElapsedTimer clock_, lived_;
  double worst_ms_ = 0.0;
};

// Answers the next QMessageBox that becomes QApplication::activeModalWidget() while it lives (the
// studio's prompts are real modal boxes): polled by a 10 ms timer, which runs inside the box's own
// event loop, so it works for boxes opened from code the test calls. Clicks the standard `button`
// or the button whose objectName is `button_name`, once, after recording the box's texts and
// saving a grab of it as ScreenshotPath(screenshot) when a name is given.
class MessageBoxAnswerer {
 public:
  explicit MessageBoxAnswerer(QMessageBox::StandardButton button, std::string screenshot = {});
  explicit MessageBoxAnswerer(QString button_name, std::string screenshot = {});
  bool answered() const { return answered_; }
  const QString& object_name() const { return object_name_; }
  const QString& text() const { return text_; }          // the box's text
  const QString& informative() const { return informative_; }
  const QStringList& buttons() const { return buttons_; }  // the texts of its buttons

 private:
  void Poll();
  QMessageBox::StandardButton button_ = QMessageBox::NoButton;
  QString button_name_;
  std::string screenshot_;
  QTimer timer_;
  bool answered_ = false;
  QString object_name_, text_, informative_;
  QStringList buttons_;
};

// A studio main window at 1280×800, shown and exposed, with the error log emptied.
std::unique_ptr<viewer::MainWindow> ShownWindow();

// Opens the session and the take in `window` and waits for the take to load. Fails the test
// (ADD_FAILURE) and returns false otherwise.
bool OpenSessionAndTake(viewer::MainWindow& window, const std::filesystem::path& session, const std::string& take);

// Equal positions (NaN = NaN, otherwise bit for bit) and flags.
::testing::AssertionResult SamplesMatch(const core::Take& a, const core::Take& b);

// Every file under `dir` (recursively) by relative path, with its bytes: "byte-identical" checks.
std::map<std::string, std::string> FileSnapshot(const std::filesystem::path& dir);

// <build>/viewer-screenshots/<name>.png; the folder is created.
// The first take of a session by id (its takes/ folder's names in order), or "" when it has none.
std::string FirstTake(const std::filesystem::path& session);

std::filesystem::path ScreenshotPath(const std::string& name);
// Grabs `window` (GL content included) and saves it as ScreenshotPath(name); returns the image.
QImage SaveWindowShot(viewer::MainWindow& window, const std::string& name);

// Pixels of `image` inside the rectangle [x, y, w, h] (all when w == 0) whose colour is near
// `rgb`: each channel within `tolerance`, after scaling the pixel so its brightest channel matches
// the target's (lit spheres are darker at their rims).
int CountPixelsNear(const QImage& image, int r, int g, int b, int tolerance, int x = 0, int y = 0, int w = 0, int h = 0);

}  // namespace facecap::test

#pragma once
// One listener's session of a perceptual test (facecap-listen EXP --listener ID; docs/experiment.md):
// plays each stimulus video of the listener's order with its audio, then offers the forced choice
// (one button per answer category) and, when the design allows, a replay. Every answer goes to
// disk (experiment::ListenerSession, fdatasync'd) before the next stimulus is loaded; reopening
// the same listener resumes at the first unanswered trial.
//
// The response time runs from the end of the stimulus's first playing to the click: the choice
// is offered only once the whole stimulus has been seen, as in the paper's test.
#include <cstdint>
#include <memory>
#include <vector>

#include <QElapsedTimer>
#include <QImage>
#include <QString>
#include <QWidget>

#include "experiment/listener_session.h"

class QLabel;
class QPushButton;

namespace facecap::viewer {

class AudioPlayback;
class PlaybackClock;

class ListenerWindow : public QWidget {
  Q_OBJECT

 public:
  // Throws what experiment::ListenerSession throws (an unknown listener, a damaged answers file).
  ListenerWindow(const std::filesystem::path& exp, const std::string& listener, QWidget* parent = nullptr);
  ~ListenerWindow() override;

  const experiment::ListenerSession& session() const { return *session_; }
  // For tests and scripts: whether the answer buttons take a click now, the trial on screen
  // (1-based; 0 when finished), how often the current stimulus has played.
  bool answering() const { return answering_; }
  int trial() const { return session_->finished() ? 0 : session_->answered() + 1; }
  int playings() const { return playings_; }
  // The decoded frame on screen (null before the first).
  const QImage& frame() const { return shown_; }

 signals:
  void AnswerRecorded(int trial, const QString& category);
  void AnswersOpen();    // the current stimulus has played once: a choice can be made
  void SessionFinished();

 private:
  void LoadCurrent();
  void Play();
  void ShowFrame(std::int64_t frame);
  void PlaybackEnded();
  void Choose(const QString& category);
  void UpdateButtons();

  std::unique_ptr<experiment::ListenerSession> session_;
  PlaybackClock* clock_;
  AudioPlayback* audio_;
  QLabel* title_;
  QLabel* picture_;
  QLabel* status_;
  std::vector<QPushButton*> answer_buttons_;
  QPushButton* replay_;
  std::vector<QImage> frames_;
  double fps_ = 25.0;
  QImage shown_;
  QElapsedTimer since_end_;
  bool answering_ = false, playing_ = false;
  int playings_ = 0;
};

}  // namespace facecap::viewer

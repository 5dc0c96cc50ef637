#pragma once
// The timeline panel: transport (play/pause, step, start/end, speed), a scrub slider, the frame
// and time, and the painted tracks. Playback runs on a PlaybackClock at the take's rate × speed.
// Label edits from the tracks become undoable commands that save the label file at once.
#include <QWidget>

class QComboBox;
class QLabel;
class QPushButton;
class QSlider;
class QSpinBox;

namespace facecap::viewer {

class PlaybackClock;
class StudioContext;
class TimelineTracks;

class TimelinePanel : public QWidget {
  Q_OBJECT

 public:
  explicit TimelinePanel(StudioContext* context, QWidget* parent = nullptr);

  TimelineTracks* tracks() const { return tracks_; }
  PlaybackClock* clock() const { return clock_; }
  QSlider* slider() const { return slider_; }
  QPushButton* play_button() const { return play_; }
  void SetSpeed(double speed);

  void Play();
  void Pause();
  void Step(int frames);

 private:
  void OnTakeOpened();
  void OnFrameChanged();
  void MoveBoundary(const QString& tier, int index, double t_s);
  void EditLabel(const QString& tier, int index, const QString& label);

  StudioContext* context_;
  PlaybackClock* clock_;
  TimelineTracks* tracks_;
  QPushButton* play_;
  QSlider* slider_;
  QSpinBox* frame_;
  QComboBox* speed_;
  QLabel *time_, *source_;
};

}  // namespace facecap::viewer

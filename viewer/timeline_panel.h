#pragma once
// The timeline panel: transport (play/pause, step, start/end, speed), a scrub slider, the frame
// and time, and the painted tracks. Playback runs on a PlaybackClock at the take's rate × speed.
// Label edits from the tracks become undoable commands (kept in memory until the take is saved). The
// take's speech plays along through AudioPlayback when there is an audio output (a mute button;
// a "no audio device" note otherwise, and playback runs silent).
#include <cstdint>

#include <QWidget>

class QComboBox;
class QLabel;
class QPushButton;
class QSlider;
class QSpinBox;

namespace facecap::viewer {

class AudioPlayback;
class PlaybackClock;
class StudioContext;
class TimelineTracks;

class TimelinePanel : public QWidget {
  Q_OBJECT

 public:
  explicit TimelinePanel(StudioContext* context, QWidget* parent = nullptr);

  TimelineTracks* tracks() const { return tracks_; }
  PlaybackClock* clock() const { return clock_; }
  AudioPlayback* audio() const { return audio_; }
  QLabel* audio_note() const { return audio_note_; }
  QSlider* slider() const { return slider_; }
  QPushButton* play_button() const { return play_; }
  void SetSpeed(double speed);

  void Play();
  void Pause();
  void Step(int frames);
  void FirstFrame();  // Home, and the first-frame button
  void LastFrame();   // End, and the last-frame button
  // What dragging a boundary / editing a label in the tracks does (also the command line's --edit):
  // the boundary after file interval `index` of `tier` to take time t_s, or the label of interval
  // `index`, as an undoable edit.
  void MoveBoundary(const QString& tier, int index, double t_s);
  void EditLabel(const QString& tier, int index, const QString& label);

 private:
  void OnTakeOpened();
  void OnFrameChanged();
  // Starts the audio at the clock's frame and speed when playing, else stops it.
  void SyncAudio();
  void ShowAudioState();

  StudioContext* context_;
  PlaybackClock* clock_;
  AudioPlayback* audio_;
  TimelineTracks* tracks_;
  QPushButton *play_, *mute_;
  QSlider* slider_;
  QSpinBox* frame_;
  QComboBox* speed_;
  QLabel *time_, *source_, *audio_note_;
  std::int64_t last_played_frame_ = -1;  // a frame before it means the clock looped: restart the audio
};

}  // namespace facecap::viewer

#pragma once
// The timeline panel: transport (play/pause, step, start/end, speed), a scrub slider, the frame
// and time, and the painted tracks. Playback runs on a PlaybackClock at the take's rate × speed.
// Label edits from the tracks become undoable commands (kept in memory until the take is saved). The
// take's speech plays along through AudioPlayback when there is an audio output (a mute button;
// a "no audio device" note otherwise, and playback runs silent).
#include <cstdint>
#include <functional>

#include <QWidget>

#include "core/annotation.h"

class QComboBox;
class QLabel;
class QPushButton;
class QSlider;
class QSpinBox;

namespace facecap::viewer {

class AudioPlayback;
struct LabelEdit;
class TakeLabels;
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
  // The other label edits (TakeLabels' Plan… functions; times in take time, indices in the file's
  // tier), each one undoable command; false, with the reason reported, when it cannot be made.
  bool AddBoundary(const QString& tier, double t_s);
  bool RemoveBoundary(const QString& tier, int index);
  bool InsertTier(int file_position, const QString& name, core::TierKind kind);
  bool RemoveTier(const QString& tier);
  bool RenameTier(const QString& tier, const QString& new_name);
  bool AddPoint(const QString& tier, double t_s, const QString& label);
  bool RemovePoint(const QString& tier, int index);
  bool MovePoint(const QString& tier, int index, double t_s);
  bool EditPointLabel(const QString& tier, int index, const QString& label);
  // Praat's "play selection" (Tab in the tracks, Shift+Space, the button): plays exactly the time
  // selection (the view when nothing is selected) and stops at its end; the frame follows.
  void PlaySelection();
  QPushButton* play_selection_button() const { return play_selection_; }

 private:
  void OnTakeOpened();
  void OnFrameChanged();
  // Starts the audio at the clock's frame and speed when playing, else stops it.
  void SyncAudio();
  void ShowAudioState();
  bool PushLabelEdit(const std::function<LabelEdit(const TakeLabels&)>& plan, const QString& failure);

  StudioContext* context_;
  PlaybackClock* clock_;
  AudioPlayback* audio_;
  TimelineTracks* tracks_;
  QPushButton *play_, *mute_, *play_selection_;
  QSlider* slider_;
  QSpinBox* frame_;
  QComboBox* speed_;
  QLabel *time_, *source_, *audio_note_;
  std::int64_t last_played_frame_ = -1;  // a frame before it means the clock looped: restart the audio
  // Playing a selection: where it ends (take time, < 0 otherwise) and whether the audio has yet to
  // start at its exact beginning.
  double selection_t0_s_ = 0.0, selection_end_s_ = -1.0;
  bool selection_start_pending_ = false;
};

}  // namespace facecap::viewer

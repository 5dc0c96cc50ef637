#pragma once
// Plays a take at its own rate times a speed factor. Frames follow the wall clock (frame =
// start + elapsed · rate · speed), not a count of timer ticks, so a slow paint drops frames
// instead of slowing playback down.
#include <cstdint>

#include <QElapsedTimer>
#include <QObject>
#include <QTimer>

namespace facecap::viewer {

class PlaybackClock : public QObject {
  Q_OBJECT

 public:
  explicit PlaybackClock(QObject* parent = nullptr);

  void SetTake(double rate_hz, std::int64_t frames);
  void SetSpeed(double speed);  // > 0; 1 = the take's own rate
  double speed() const { return speed_; }
  bool playing() const { return timer_.isActive(); }
  void SetLoop(bool loop) { loop_ = loop; }

  void Play(std::int64_t from_frame);
  void Pause();
  // The frame the clock shows for the elapsed time (while playing).
  std::int64_t CurrentFrame() const;

 signals:
  void FrameDue(std::int64_t frame);
  void PlayingChanged(bool playing);

 private:
  void Tick();

  QTimer timer_;
  QElapsedTimer elapsed_;
  double rate_hz_ = 60.0, speed_ = 1.0;
  std::int64_t frames_ = 0, start_frame_ = 0, last_frame_ = -1;
  bool loop_ = false;
};

}  // namespace facecap::viewer

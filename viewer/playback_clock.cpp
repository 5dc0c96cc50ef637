#include "viewer/playback_clock.h"

#include <algorithm>
#include <cmath>

namespace facecap::viewer {

PlaybackClock::PlaybackClock(QObject* parent) : QObject(parent) {
  timer_.setTimerType(Qt::PreciseTimer);
  timer_.setInterval(8);  // twice per 60 Hz frame, so no frame is shown late by more than 8 ms
  connect(&timer_, &QTimer::timeout, this, &PlaybackClock::Tick);
}

void PlaybackClock::SetTake(double rate_hz, std::int64_t frames) {
  Pause();
  rate_hz_ = rate_hz > 0 ? rate_hz : 60.0;
  frames_ = frames;
}

void PlaybackClock::SetSpeed(double speed) {
  if (!(speed > 0)) return;
  if (playing()) {
    // Re-anchor so the frame shown does not jump when the speed changes.
    start_frame_ = CurrentFrame();
    elapsed_.restart();
  }
  speed_ = speed;
}

void PlaybackClock::Play(std::int64_t from_frame) {
  if (frames_ <= 0) return;
  start_frame_ = from_frame >= frames_ - 1 ? 0 : std::max<std::int64_t>(from_frame, 0);
  last_frame_ = -1;
  elapsed_.start();
  timer_.start();
  emit PlayingChanged(true);
  Tick();
}

void PlaybackClock::Pause() {
  if (!timer_.isActive()) return;
  timer_.stop();
  emit PlayingChanged(false);
}

std::int64_t PlaybackClock::CurrentFrame() const {
  const double seconds = static_cast<double>(elapsed_.nsecsElapsed()) * 1e-9;
  return start_frame_ + static_cast<std::int64_t>(std::floor(seconds * rate_hz_ * speed_));
}

void PlaybackClock::Tick() {
  std::int64_t frame = CurrentFrame();
  if (frame >= frames_) {
    if (loop_) {
      start_frame_ = 0;
      elapsed_.restart();
      frame = 0;
    } else {
      frame = frames_ - 1;
      if (frame != last_frame_) emit FrameDue(frame);
      Pause();
      return;
    }
  }
  if (frame != last_frame_) {
    last_frame_ = frame;
    emit FrameDue(frame);
  }
}

}  // namespace facecap::viewer

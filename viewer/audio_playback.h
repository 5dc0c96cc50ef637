#pragma once
// Plays the open take's speech channel while the timeline plays, through Qt Multimedia's
// QAudioSink in pull mode: a QIODevice (SpeechSource) hands out the take's 16-bit speech samples
// from the current frame's time, resampled by linear interpolation so that any speed plays in
// step with the PlaybackClock (pitch follows the speed, as a tape would; nothing is muted at
// 0.1×–4×). The timeline restarts it on play, speed change and unmute and stops it on pause,
// scrub and at the end. Without an audio output (QMediaDevices::audioOutputs() empty, as on xvfb
// CI) it does nothing and note() says so; playback itself never depends on it.
#include <cstdint>
#include <memory>
#include <mutex>

#include <QAudioFormat>
#include <QIODevice>
#include <QObject>
#include <QString>

#include "viewer/waveform.h"

class QAudioDevice;
class QAudioSink;
class QMediaDevices;

namespace facecap::viewer {

// Where the audio for playing from `frame` at `speed` starts and how fast it is read (pure, so it
// is tested on values).
struct AudioSegment {
  // Index into SpeechPcm::samples of the frame's take time, frame / take rate: negative when the
  // audio starts after that frame (silence is played until it does).
  std::int64_t first_sample = 0;
  // Source samples per output sample: speed · source rate / output rate.
  double source_step = 1.0;
  // false when the frame is past the end of the audio, or for a rate or speed ≤ 0.
  bool audible = false;
};
AudioSegment PickAudioSegment(std::int64_t frame, double take_rate_hz, const SpeechPcm& speech, double speed,
                              double output_rate_hz);

// The speech samples [first, end) that play take time [t0_s, t1_s): round(t · rate) from the
// speech's start, clamped into the samples (empty when the stretch misses them).
struct SampleRange {
  std::int64_t first = 0, end = 0;
  bool empty() const { return end <= first; }
  bool operator==(const SampleRange&) const = default;
};
SampleRange PickSampleRange(double t0_s, double t1_s, const SpeechPcm& speech);

// The pull-mode source: reads the PCM from a position at a step, writing Int16 or Float frames of
// `channels` channels (the mono speech copied to each). Zeros outside the samples.
class SpeechSource : public QIODevice {
 public:
  explicit SpeechSource(QObject* parent = nullptr) : QIODevice(parent) {}
  // Plays from the segment's first sample on; silence from sample `end_sample` on (a selection's
  // end), never when it is < 0.
  void Reset(std::shared_ptr<const SpeechPcm> speech, const AudioSegment& segment, const QAudioFormat& format,
             std::int64_t end_sample = -1);
  bool isSequential() const override { return true; }
  qint64 bytesAvailable() const override { return 1 << 16; }  // an endless stream until stopped

 protected:
  qint64 readData(char* data, qint64 max_size) override;
  qint64 writeData(const char*, qint64) override { return -1; }

 private:
  std::mutex mutex_;  // the sink may pull from its own thread on some backends
  std::shared_ptr<const SpeechPcm> speech_;
  double position_ = 0.0, step_ = 1.0;
  std::int64_t end_sample_ = -1;
  QAudioFormat format_;
};

class AudioPlayback : public QObject {
  Q_OBJECT

 public:
  explicit AudioPlayback(QObject* parent = nullptr);
  ~AudioPlayback() override;

  bool device_available() const { return device_available_; }
  void SetSpeech(std::shared_ptr<const SpeechPcm> speech);  // stops; nullptr = the take has no audio
  bool has_speech() const { return speech_ && !speech_->samples.empty(); }
  void SetMuted(bool muted);  // stops when muting; the caller restarts after unmuting
  bool muted() const { return muted_; }

  // Plays from the take time of `frame` at `speed` (restarts when already playing). Does nothing
  // without a device or speech, or when muted.
  void Start(std::int64_t frame, double take_rate_hz, double speed);
  // Plays exactly take time [t0_s, t1_s) at `speed` (Praat's "play selection"): the samples
  // PickSampleRange gives, then silence; the caller stops it at the end. requested_range() keeps
  // what was asked for even when nothing can sound (no device, muted), so it can be checked.
  void PlayRange(double t0_s, double t1_s, double speed);
  const SampleRange& requested_range() const { return requested_range_; }
  void Stop();
  bool active() const { return sink_ != nullptr; }
  // Why playback is silent ("no audio device: playback is silent", "muted", "no speech audio"),
  // empty when audio plays.
  QString note() const;

 signals:
  void StateChanged();  // device list, speech or mute changed (note() may differ)

 private:
  void RefreshDevices();
  // Starts the sink at `segment`, silent from `end_sample` on (< 0: never).
  void StartSink(const AudioSegment& segment, std::int64_t end_sample, const QAudioFormat& format, const QAudioDevice& device);
  bool PickDevice(QAudioDevice& device, QAudioFormat& format) const;
  SampleRange requested_range_;

  QMediaDevices* devices_;
  bool device_available_ = false, muted_ = false;
  std::shared_ptr<const SpeechPcm> speech_;
  QAudioSink* sink_ = nullptr;
  SpeechSource* source_;
};

}  // namespace facecap::viewer

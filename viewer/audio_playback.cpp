#include "viewer/audio_playback.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <QAudioDevice>
#include <QAudioSink>
#include <QMediaDevices>

namespace facecap::viewer {

AudioSegment PickAudioSegment(std::int64_t frame, double take_rate_hz, const SpeechPcm& speech, double speed,
                              double output_rate_hz) {
  AudioSegment segment;
  if (!(take_rate_hz > 0) || !(speech.rate_hz > 0) || !(speed > 0) || !(output_rate_hz > 0)) return segment;
  const double take_time_s = static_cast<double>(frame) / take_rate_hz;
  segment.first_sample = std::llround((take_time_s - speech.start_s) * speech.rate_hz);
  segment.source_step = speed * speech.rate_hz / output_rate_hz;
  segment.audible = segment.first_sample < static_cast<std::int64_t>(speech.samples.size());
  return segment;
}

SampleRange PickSampleRange(double t0_s, double t1_s, const SpeechPcm& speech) {
  SampleRange range;
  if (!(speech.rate_hz > 0) || !(t1_s > t0_s)) return range;
  const auto count = static_cast<std::int64_t>(speech.samples.size());
  range.first = std::clamp<std::int64_t>(std::llround((t0_s - speech.start_s) * speech.rate_hz), 0, count);
  range.end = std::clamp<std::int64_t>(std::llround((t1_s - speech.start_s) * speech.rate_hz), range.first, count);
  return range;
}

void SpeechSource::Reset(std::shared_ptr<const SpeechPcm> speech, const AudioSegment& segment,
                         const QAudioFormat& format, std::int64_t end_sample) {
  const std::lock_guard lock(mutex_);
  end_sample_ = end_sample;
  speech_ = std::move(speech);
  position_ = static_cast<double>(segment.first_sample);
  step_ = segment.source_step;
  format_ = format;
}

qint64 SpeechSource::readData(char* data, qint64 max_size) {
  const std::lock_guard lock(mutex_);
  const int channels = std::max(1, format_.channelCount());
  const bool floats = format_.sampleFormat() == QAudioFormat::Float;
  const int bytes_per_sample = floats ? 4 : 2;
  const qint64 frames = max_size / (channels * bytes_per_sample);
  const auto all = speech_ ? static_cast<std::int64_t>(speech_->samples.size()) : 0;
  const std::int64_t count = end_sample_ >= 0 ? std::min(all, end_sample_) : all;
  for (qint64 f = 0; f < frames; ++f) {
    // Linear interpolation between the two source samples around the position.
    const double floor_position = std::floor(position_);
    const auto i = static_cast<std::int64_t>(floor_position);
    const double frac = position_ - floor_position;
    auto at = [&](std::int64_t k) { return k >= 0 && k < count ? speech_->samples[static_cast<std::size_t>(k)] / 32768.0 : 0.0; };
    const double value = at(i) * (1.0 - frac) + at(i + 1) * frac;
    position_ += step_;
    for (int c = 0; c < channels; ++c) {
      char* out = data + (f * channels + c) * bytes_per_sample;
      if (floats) {
        const auto v = static_cast<float>(value);
        std::memcpy(out, &v, sizeof v);
      } else {
        const auto v = static_cast<std::int16_t>(std::lround(std::clamp(value * 32768.0, -32768.0, 32767.0)));
        std::memcpy(out, &v, sizeof v);
      }
    }
  }
  return frames * channels * bytes_per_sample;
}

AudioPlayback::AudioPlayback(QObject* parent)
    : QObject(parent), devices_(new QMediaDevices(this)), source_(new SpeechSource(this)) {
  connect(devices_, &QMediaDevices::audioOutputsChanged, this, &AudioPlayback::RefreshDevices);
  RefreshDevices();
}

AudioPlayback::~AudioPlayback() { Stop(); }

void AudioPlayback::RefreshDevices() {
  const bool available = !QMediaDevices::audioOutputs().isEmpty();
  if (!available) Stop();
  if (available != device_available_) {
    device_available_ = available;
    emit StateChanged();
  }
}

void AudioPlayback::SetSpeech(std::shared_ptr<const SpeechPcm> speech) {
  Stop();
  speech_ = std::move(speech);
  emit StateChanged();
}

void AudioPlayback::SetMuted(bool muted) {
  if (muted == muted_) return;
  muted_ = muted;
  if (muted_) Stop();
  emit StateChanged();
}

bool AudioPlayback::PickDevice(QAudioDevice& device, QAudioFormat& format) const {
  if (!device_available_ || muted_ || !has_speech()) return false;
  device = QMediaDevices::defaultAudioOutput();
  if (device.isNull()) return false;
  // The device's own rate and channels (no resampling in the backend); 16-bit, else float.
  format = device.preferredFormat();
  format.setSampleFormat(QAudioFormat::Int16);
  if (!device.isFormatSupported(format)) format.setSampleFormat(QAudioFormat::Float);
  return true;
}

void AudioPlayback::StartSink(const AudioSegment& segment, std::int64_t end_sample, const QAudioFormat& format,
                              const QAudioDevice& device) {
  source_->close();
  source_->Reset(speech_, segment, format, end_sample);
  source_->open(QIODevice::ReadOnly | QIODevice::Unbuffered);  // no read-ahead: the sink's buffer is the only latency
  sink_ = new QAudioSink(device, format, this);
  sink_->start(source_);
}

void AudioPlayback::Start(std::int64_t frame, double take_rate_hz, double speed) {
  Stop();
  QAudioDevice device;
  QAudioFormat format;
  if (!PickDevice(device, format)) return;
  const AudioSegment segment = PickAudioSegment(frame, take_rate_hz, *speech_, speed, format.sampleRate());
  if (!segment.audible) return;
  StartSink(segment, -1, format, device);
}

void AudioPlayback::PlayRange(double t0_s, double t1_s, double speed) {
  Stop();
  requested_range_ = speech_ ? PickSampleRange(t0_s, t1_s, *speech_) : SampleRange{};
  QAudioDevice device;
  QAudioFormat format;
  if (requested_range_.empty() || !(speed > 0) || !PickDevice(device, format)) return;
  AudioSegment segment;
  segment.first_sample = requested_range_.first;
  segment.source_step = speed * speech_->rate_hz / format.sampleRate();
  segment.audible = true;
  StartSink(segment, requested_range_.end, format, device);
}

void AudioPlayback::Stop() {
  if (!sink_) return;
  sink_->stop();
  delete sink_;
  sink_ = nullptr;
  source_->close();
}

QString AudioPlayback::note() const {
  if (!device_available_) return "no audio device: playback is silent";
  if (!has_speech()) return "no speech audio";
  if (muted_) return "muted";
  return {};
}

}  // namespace facecap::viewer

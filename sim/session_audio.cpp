#include "sim/session_audio.h"

#include <algorithm>
#include <cmath>

namespace facecap::sim {
namespace {

constexpr double kSpeechGain = 0.8;
constexpr double kRoomNoiseRms = 0.0005;
constexpr double kFileLeadS = 1.0;  // per-take files start about this long before the capture

// Linear-interpolation resampling: enough for a simulator (the speech is band-limited well below
// the new Nyquist), and cheap for a paper-scale session. `clock_scale` stretches the speech by the
// recorder's drift (a second of speech spans clock_scale seconds of audio time).
void AddResampled(const std::vector<float>& in, double in_rate, double file_rate, double clock_scale, double start_s,
                  std::vector<float>& out) {
  if (in.empty()) return;
  const auto first = static_cast<std::int64_t>(std::ceil(start_s * file_rate));
  const double last = static_cast<double>(in.size() - 1);
  for (std::int64_t i = std::max<std::int64_t>(first, 0); i < static_cast<std::int64_t>(out.size()); ++i) {
    const double position = (static_cast<double>(i) / file_rate - start_s) / clock_scale * in_rate;
    if (position > last) break;
    const auto k = static_cast<std::size_t>(std::max(0.0, position));
    const double frac = position - static_cast<double>(k);
    const double value = k + 1 < in.size() ? in[k] * (1 - frac) + in[k + 1] * frac : in[k];
    out[static_cast<std::size_t>(i)] += static_cast<float>(kSpeechGain * value);
  }
}

}  // namespace

SessionClock PlanSession(const SimulationOptions& options, std::vector<SimulatedTake>& takes, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SessionClock clock;
  clock.drift_ppm = options.max_drift_ppm * (2 * unit(rng) - 1);
  clock.offset_s = 0.5 + 1.5 * unit(rng);
  clock.timecode_zero = {10, 0, 0, 0};
  const double ltc_frame = 1.0 / options.sync_signal.ltc_fps;
  double tracker_s = 0.5 + unit(rng);
  for (std::size_t i = 0; i < takes.size(); ++i) {
    SimulatedTake& take = takes[i];
    // Captures start on a timecode frame boundary, as a QTM capture synced to LTC does.
    if (options.sync == SyncMode::kLtc) tracker_s = std::ceil(tracker_s / ltc_frame) * ltc_frame;
    take.capture_start_s = tracker_s;
    take.timecode = clock.timecode_zero.Plus(std::llround(tracker_s / ltc_frame), options.sync_signal.ltc_fps);
    if (options.audio == AudioMode::kSession) {
      take.audio_file = "audio/session.wav";
      take.audio_offset_s = clock.AudioTime(tracker_s, clock.offset_s);
    } else {
      take.audio_file = "audio/" + take.id + ".wav";
      take.audio_offset_s = kFileLeadS * (0.5 + unit(rng));
    }
    const double pause = options.min_pause_s + (options.max_pause_s - options.min_pause_s) * unit(rng);
    tracker_s += take.markers.duration_s() + pause;
  }
  return clock;
}

std::vector<SessionAudio> RenderAudio(const SimulationOptions& options, const SessionClock& clock,
                                      const std::vector<SimulatedTake>& takes, std::mt19937_64& rng) {
  std::vector<SessionAudio> files;
  for (const auto& take : takes) {
    if (files.empty() || files.back().file != take.audio_file) files.push_back({take.audio_file, {}, {}, {}});
    files.back().takes.push_back(&take);
  }
  const double scale = 1.0 + 1e-6 * clock.drift_ppm;
  const double rate = options.audio_rate_hz;
  for (auto& file : files) {
    const SimulatedTake& last = *file.takes.back();
    const double end_s = last.audio_offset_s + last.markers.duration_s() * scale + 1.0;
    const auto samples = static_cast<std::size_t>(std::ceil(end_s * rate));
    std::vector<float> speech(samples, 0.0f), sync(samples, 0.0f);
    // Tracker time of this file's audio zero: the file's offset maps its first capture.
    const SimulatedTake& first = *file.takes.front();
    const double file_zero_tracker_s = first.capture_start_s - first.audio_offset_s / scale;
    for (const SimulatedTake* take : file.takes) {
      const double speech_start = take->audio_offset_s + options.pre_roll_s * scale;
      AddResampled(take->speech.audio, take->speech.rate_hz, rate, scale, speech_start, speech);
      if (options.sync == SyncMode::kPulses) {
        std::vector<double> frame_times(static_cast<std::size_t>(take->markers.frame_count()));
        for (std::size_t k = 0; k < frame_times.size(); ++k)
          frame_times[k] = take->audio_offset_s + static_cast<double>(k) / options.rate_hz * scale;
        AddFramePulses(frame_times, scale / options.rate_hz, rate, options.sync_signal, sync);
      }
    }
    if (options.sync == SyncMode::kLtc) {
      // The timecode generator runs through the whole recording, on the tracker's clock.
      const double ltc_frame = 1.0 / options.sync_signal.ltc_fps;
      const double first_frame_tracker_s = std::ceil(std::max(0.0, file_zero_tracker_s) / ltc_frame) * ltc_frame;
      const double start_audio_s = (first_frame_tracker_s - file_zero_tracker_s) * scale;
      const SmpteTimecode start =
          clock.timecode_zero.Plus(std::llround(first_frame_tracker_s / ltc_frame), options.sync_signal.ltc_fps);
      AddLtc(start_audio_s, end_s / scale, start, rate, clock.drift_ppm, options.sync_signal, sync);
    }
    ApplyRecorderChain(rate, options.sync_signal, rng, sync);
    std::normal_distribution<float> room(0.0f, static_cast<float>(kRoomNoiseRms));
    file.audio = core::AudioTrack(2, static_cast<std::int64_t>(samples), rate);
    file.audio.channel_names = {"speech", "sync"};
    for (std::size_t i = 0; i < samples; ++i) {
      file.audio.samples(static_cast<std::int64_t>(i), 0) = speech[i] + room(rng);
      file.audio.samples(static_cast<std::int64_t>(i), 1) = sync[i];
    }
  }
  return files;
}

core::Annotation AlignerLabels(const SessionAudio& audio, const SessionClock& clock, double jitter_s,
                               const AlignerErrorOptions& errors, std::mt19937_64& rng) {
  const double scale = 1.0 + 1e-6 * clock.drift_ppm;
  std::uniform_real_distribution<double> jitter(-jitter_s, jitter_s);
  core::Annotation labels;
  labels.end_s = audio.audio.duration_s();
  core::LabelTier words{"words", core::TierKind::kInterval, 0.0, labels.end_s, {}, {}};
  core::LabelTier phones{"phones", core::TierKind::kInterval, 0.0, labels.end_s, {}, {}};
  for (const SimulatedTake* take : audio.takes) {
    auto to_audio = [&](double take_s) { return take->audio_offset_s + take_s * scale; };
    // Boundaries inside the utterance get the aligner's error; order and a 10 ms minimum kept.
    const auto& truth = take->truth.phones.intervals;
    std::vector<double> bounds;
    for (std::size_t k = 1; k < truth.size(); ++k) bounds.push_back(to_audio(truth[k].start_s) + jitter(rng));
    for (std::size_t k = 1; k < bounds.size(); ++k) bounds[k] = std::max(bounds[k], bounds[k - 1] + 0.01);
    const double start = to_audio(truth.front().start_s), end = to_audio(truth.back().end_s);
    std::vector<core::Interval> utterance;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const double a = k == 0 ? start : bounds[k - 1], b = k + 1 < truth.size() ? bounds[k] : end;
      // The leading and trailing silences are the aligner's "" (no speech); inner pauses "sil".
      const bool edge = k == 0 || k + 1 == truth.size();
      utterance.push_back({a, std::max(b, a + 1e-3), edge ? "" : (truth[k].label == "_" ? "sil" : truth[k].label)});
    }
    ApplyAlignerErrors(utterance, errors, rng);
    phones.intervals.insert(phones.intervals.end(), utterance.begin(), utterance.end());
    for (const auto& word : take->truth.words.intervals)
      if (!word.label.empty()) words.intervals.push_back({to_audio(word.start_s), to_audio(word.end_s), word.label});
  }
  labels.tiers = {std::move(words), std::move(phones)};
  return labels;
}

}  // namespace facecap::sim

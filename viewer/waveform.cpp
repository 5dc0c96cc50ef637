#include "viewer/waveform.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/io/audio_stream.h"
#include "viewer/label_document.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

std::pair<float, float> Envelope::Range(double t0_s, double t1_s) const {
  const auto n = static_cast<std::int64_t>(min.size());
  std::int64_t a = static_cast<std::int64_t>(std::floor(t0_s * buckets_per_s));
  std::int64_t b = static_cast<std::int64_t>(std::ceil(t1_s * buckets_per_s));
  a = std::clamp<std::int64_t>(a, 0, n);
  b = std::clamp<std::int64_t>(std::max(b, a + 1), 0, n);
  if (a >= b) return {0.0f, 0.0f};
  float lo = min[a], hi = max[a];
  for (std::int64_t k = a + 1; k < b; ++k) {
    lo = std::min(lo, min[k]);
    hi = std::max(hi, max[k]);
  }
  return {lo, hi};
}

Envelope MakeEnvelope(const float* samples, std::int64_t count, std::int64_t stride, double rate_hz, double start_s,
                      double buckets_per_s) {
  Envelope envelope;
  envelope.buckets_per_s = buckets_per_s;
  if (count <= 0 || !(rate_hz > 0)) return envelope;
  const double end_s = start_s + static_cast<double>(count) / rate_hz;
  const auto buckets = static_cast<std::int64_t>(std::ceil(std::max(0.0, end_s) * buckets_per_s));
  envelope.min.assign(buckets, 0.0f);
  envelope.max.assign(buckets, 0.0f);
  std::vector<bool> seen(buckets, false);
  for (std::int64_t i = 0; i < count; ++i) {
    const double t = start_s + static_cast<double>(i) / rate_hz;
    if (t < 0) continue;
    const auto k = std::min<std::int64_t>(static_cast<std::int64_t>(t * buckets_per_s), buckets - 1);
    const float v = samples[i * stride];
    if (!seen[k]) {
      envelope.min[k] = envelope.max[k] = v;
      seen[k] = true;
    } else {
      envelope.min[k] = std::min(envelope.min[k], v);
      envelope.max[k] = std::max(envelope.max[k], v);
    }
  }
  return envelope;
}

std::shared_ptr<const SpeechPcm> MakeSpeechPcm(const float* samples, std::int64_t count, std::int64_t stride,
                                               double rate_hz, double start_s) {
  auto pcm = std::make_shared<SpeechPcm>();
  pcm->rate_hz = rate_hz;
  pcm->start_s = start_s;
  pcm->samples.resize(static_cast<std::size_t>(std::max<std::int64_t>(count, 0)));
  for (std::int64_t i = 0; i < count; ++i)
    pcm->samples[static_cast<std::size_t>(i)] =
        static_cast<std::int16_t>(std::lround(std::clamp(samples[i * stride], -1.0f, 1.0f) * 32767.0f));
  return pcm;
}

std::optional<TakeAudio> LoadTakeAudio(const prep::SessionContext& context, const TakeData& take, std::string* note) {
  const double duration = take.lab.duration_s();
  const fs::path own = take.dir / "audio.wav";
  fs::path file;
  double start_s = 0.0, scale = 1.0;
  std::string source;
  if (fs::exists(own)) {
    file = own;
    source = "takes/" + take.id + "/audio.wav";
  } else if (auto sync = FindTakeSync(context, take); sync && !sync->audio_file.empty() &&
                                                        fs::exists(context.session_dir / sync->audio_file)) {
    file = context.session_dir / sync->audio_file;
    start_s = -sync->offset_s / sync->scale;  // sample 0 of the recording in take time
    scale = sync->scale;
    source = sync->audio_file + " (" + sync->origin + ")";
  } else {
    if (note) *note = "no audio: takes/" + take.id + "/audio.wav absent and no sync to cut the recording";
    return std::nullopt;
  }
  // Only the take's stretch of the file is read: a session recording is hours long (a paper-scale
  // session's is 650 MB), and a take is seconds of it.
  const io::AudioReader reader(file);
  const int channels = reader.channel_count();
  const double rate = reader.rate_hz() * scale;  // recording samples per take second
  const auto first = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(-start_s * rate)), 0, reader.frame_count());
  const auto wanted = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil((duration - start_s) * rate)), first,
                                               reader.frame_count()) - first;
  std::vector<float> samples(static_cast<std::size_t>(wanted * channels));
  const std::int64_t count = reader.ReadFloat(first, wanted, samples.data());
  const double first_s = start_s + static_cast<double>(first) / rate;
  TakeAudio audio;
  audio.source = source;
  audio.duration_s = duration;
  for (int c = 0; c < channels; ++c) {
    Envelope envelope = MakeEnvelope(samples.data() + c, count, channels, rate, first_s);
    envelope.name = c == context.info.speech_channel ? "speech" : c == context.info.sync_channel ? "sync" : "ch " + std::to_string(c + 1);
    audio.channels.push_back(std::move(envelope));
  }
  // Playback plays the speech channel (session.json speech_channel; the first when it names none).
  // Its rate is the recording's own: the sync scale (ppm) is inaudible over a take.
  const int speech = context.info.speech_channel >= 0 && context.info.speech_channel < channels ? context.info.speech_channel : 0;
  if (channels > 0) audio.speech = MakeSpeechPcm(samples.data() + speech, count, channels, reader.rate_hz(), first_s);
  return audio;
}

}  // namespace facecap::viewer

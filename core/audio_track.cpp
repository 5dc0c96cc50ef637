#include "core/audio_track.h"

namespace facecap::core {

AudioTrack::AudioTrack(int channels, std::int64_t frames, double rate) : rate_hz(rate) {
  samples.setZero(frames, channels);
}

std::vector<float> AudioTrack::Channel(int channel) const {
  std::vector<float> out(static_cast<size_t>(frame_count()));
  for (std::int64_t i = 0; i < frame_count(); ++i) out[static_cast<size_t>(i)] = samples(i, channel);
  return out;
}

}  // namespace facecap::core

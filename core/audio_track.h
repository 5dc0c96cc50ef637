#pragma once
// Multichannel audio at one sample rate, e.g. speech in channel 0 and the tracker's sync in 1.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace facecap::core {

class AudioTrack {
 public:
  AudioTrack() = default;
  AudioTrack(int channels, std::int64_t frames, double rate);

  int channel_count() const { return static_cast<int>(samples.cols()); }
  std::int64_t frame_count() const { return samples.rows(); }
  double duration_s() const { return rate_hz > 0 ? frame_count() / rate_hz : 0.0; }
  // One channel copied out as a contiguous vector.
  std::vector<float> Channel(int channel) const;

  double rate_hz = 0.0;
  // frames × channels, row-major (= interleaved as in WAV), full scale ±1.
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> samples;
  std::vector<std::string> channel_names;  // empty or one per channel
};

}  // namespace facecap::core

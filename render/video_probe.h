#pragma once
// Reads a video back through libavformat / libavcodec by decoding every packet: what a player
// would show (frame count, rate, size) and how long its sound really is (decoded samples, after
// the encoder's priming is dropped as the container says). Tests check written videos with it.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "render/rgb_image.h"

namespace facecap::render {

struct VideoInfo {
  int width = 0, height = 0;
  double fps = 0.0;              // the stream's average frame rate
  std::int64_t frames = 0;       // decoded pictures
  std::string video_codec;       // decoder name, e.g. "h264"
  double video_duration_s = 0.0;  // frames / fps
  bool has_audio = false;
  std::string audio_codec;
  int audio_rate_hz = 0;
  int audio_channels = 0;
  // How long the container says the sound is: the stream's duration (an MP4's edit list drops
  // the AAC encoder's priming and its padding), else where its last packet ends on the timeline.
  double audio_duration_s = 0.0;
  std::int64_t audio_samples = 0;  // decoded, per channel (the last AAC frame whole, padding included)
  double audio_decoded_s = 0.0;
};

// Decodes the first video stream and the first audio stream of `path`. `on_frame`, when given,
// receives every picture (index from 0) as RGB. Throws IoError / FormatError naming the file.
VideoInfo ProbeVideo(const std::filesystem::path& path,
                     const std::function<void(std::int64_t, const RgbImage&)>& on_frame = {});

}  // namespace facecap::render

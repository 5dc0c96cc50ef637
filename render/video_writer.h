#pragma once
// A video file with its sound, through FFmpeg's libraries (libavformat, libavcodec, libswscale,
// libswresample): H.264 (libx264; MPEG-4 part 2 where the FFmpeg build has no H.264 encoder) in
// an MP4, MOV or Matroska container from the file name, the audio as AAC. OpenCV's VideoWriter
// cannot mux audio, and a talking head without its speech is of no use to a perceptual test.
// The file is written under a temporary name beside the output and renamed into place by
// Finish(), so an interrupted render never leaves a half video under the real name.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "render/rgb_image.h"

namespace facecap::render {

struct VideoOptions {
  int width = 640;  // even: 4:2:0 chroma needs it
  int height = 480;
  double fps = 25.0;
  // Mono audio, full scale ±1, at audio_rate_hz; empty = a video without an audio track. The
  // track is made exactly as long as the video (cut, or padded with silence) so sound and
  // picture end together; rates AAC does not take are resampled to 48 kHz.
  std::vector<float> audio;
  double audio_rate_hz = 0.0;
  int crf = 20;                // H.264 constant-rate factor (lower = better, 0..51)
  int audio_bit_rate = 96000;  // AAC, bits/s

  // Throws OptionsError naming the field: width and height even and 16..8192, fps 1..240,
  // audio_rate_hz 8000..192000 when there is audio, crf 0..51, audio_bit_rate 16000..512000.
  void Check() const;
};

struct VideoSummary {
  std::int64_t frames = 0;
  double duration_s = 0.0;
  std::string video_codec;  // FFmpeg's encoder name: "libx264" or "mpeg4"
  std::string audio_codec;  // "aac", or empty without audio
  double audio_duration_s = 0.0;
};

// Whether `path`'s extension names a container the writer makes (.mp4, .mov, .mkv).
bool IsVideoPath(const std::filesystem::path& path);

class VideoWriter {
 public:
  // Opens the encoders and the temporary file. Throws OptionsError for bad options or an
  // extension that names no supported container, IoError naming the path when it cannot be
  // written, Error when FFmpeg lacks an encoder.
  VideoWriter(const std::filesystem::path& path, const VideoOptions& options);
  // Without Finish(), removes the temporary: `path` stays as it was.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Appends one frame (width × height). Throws IoError naming the path (a full disk) or Error.
  void Write(const RgbImage& frame);
  // Flushes the encoders, writes the container's index and renames the file into place.
  VideoSummary Finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facecap::render

// Videos and contact sheets: written, then read back through libavformat / libavcodec by
// decoding every packet — frame count, rate, size, the pictures in order, and the sound as long as
// the picture within one frame.
#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "core/io/fap_file.h"
#include "render/render_jobs.h"
#include "render/video_probe.h"
#include "render/video_writer.h"
#include "tests/render/render_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

using render::RgbImage;

// Frame k is a flat grey of level 40 + 3k (k < 60), so decoded frames show their order.
RgbImage Grey(int width, int height, int k) {
  RgbImage image(width, height);
  std::fill(image.pixels.begin(), image.pixels.end(), static_cast<std::uint8_t>(40 + 3 * k));
  return image;
}

std::vector<float> Tone(double seconds, double rate) {
  std::vector<float> samples(static_cast<std::size_t>(std::llround(seconds * rate)));
  for (std::size_t i = 0; i < samples.size(); ++i) samples[i] = static_cast<float>(0.25 * std::sin(0.05 * static_cast<double>(i)));
  return samples;
}

struct Case {
  double fps;
  double audio_rate;
  double audio_extra_s;  // audio longer (+) or shorter (−) than the picture
};

TEST(VideoWriter, WritesFramesInOrderWithSoundAsLongAsThePicture) {
  auto rng = Rng(4);
  const int frames = std::uniform_int_distribution<int>(30, 55)(rng);
  // 25 fps with 22.05 kHz cut; 29.97 fps with 11 kHz (not an AAC rate: resampled to 48 kHz) padded.
  for (const Case& c : {Case{25.0, 22050.0, 0.7}, Case{30000.0 / 1001.0, 11000.0, -0.5}}) {
    SCOPED_TRACE("fps " + std::to_string(c.fps));
    TempDir dir;
    const auto path = dir / "grey.mp4";
    render::VideoOptions options;
    options.width = 160;
    options.height = 120;
    options.fps = c.fps;
    options.audio = Tone(frames / c.fps + c.audio_extra_s, c.audio_rate);
    options.audio_rate_hz = c.audio_rate;
    render::VideoWriter writer(path, options);
    for (int k = 0; k < frames; ++k) writer.Write(Grey(160, 120, k));
    EXPECT_FALSE(std::filesystem::exists(path)) << "the video appears only when finished";
    const render::VideoSummary summary = writer.Finish();
    EXPECT_EQ(summary.frames, frames);
    EXPECT_EQ(summary.video_codec, "libx264");
    EXPECT_EQ(summary.audio_codec, "aac");

    std::vector<double> levels;
    const render::VideoInfo info = render::ProbeVideo(path, [&](std::int64_t, const RgbImage& picture) {
      levels.push_back(render::MeanLuma(picture, {0, 0, picture.width, picture.height}));
    });
    EXPECT_EQ(info.frames, frames);
    EXPECT_EQ(info.width, 160);
    EXPECT_EQ(info.height, 120);
    EXPECT_NEAR(info.fps, c.fps, 1e-3);
    EXPECT_EQ(info.video_codec, "h264");
    ASSERT_TRUE(info.has_audio);
    EXPECT_EQ(info.audio_codec, "aac");
    EXPECT_EQ(info.audio_channels, 1);
    EXPECT_EQ(info.audio_rate_hz, c.audio_rate == 11000.0 ? 48000 : 22050);
    EXPECT_NEAR(info.audio_duration_s, info.video_duration_s, 1.0 / c.fps)
        << "audio " << info.audio_duration_s << " s, video " << info.video_duration_s << " s";
    // Decoded, the sound ends with the encoder's padding to a whole AAC frame (1024 samples).
    EXPECT_GE(info.audio_decoded_s, info.audio_duration_s - 1e-9);
    EXPECT_LE(info.audio_decoded_s, info.audio_duration_s + 1024.0 / info.audio_rate_hz + 1e-9);
    ASSERT_EQ(levels.size(), static_cast<std::size_t>(frames));
    for (int k = 0; k < frames; ++k) EXPECT_NEAR(levels[static_cast<std::size_t>(k)], 40 + 3 * k, 2.5) << "frame " << k;
  }
}

TEST(VideoWriter, WithoutAudioHasNoAudioStreamAndUnfinishedLeavesNothing) {
  TempDir dir;
  render::VideoOptions options;
  options.width = 64;
  options.height = 48;
  {
    render::VideoWriter writer(dir / "silent.mkv", options);
    for (int k = 0; k < 10; ++k) writer.Write(Grey(64, 48, k));
    writer.Finish();
  }
  const render::VideoInfo info = render::ProbeVideo(dir / "silent.mkv");
  EXPECT_EQ(info.frames, 10);
  EXPECT_FALSE(info.has_audio);
  {
    render::VideoWriter writer(dir / "dropped.mp4", options);
    writer.Write(Grey(64, 48, 0));
  }  // destroyed without Finish: an interrupted render
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator{}), 1)
      << "only silent.mkv: no half video, no temporary";
  try {
    render::VideoWriter writer(dir / "odd.mp4", [] { render::VideoOptions o; o.width = 65; return o; }());
    FAIL() << "an odd width passed";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("width = 65"), std::string::npos) << error.what();
  }
  try {
    render::VideoWriter writer(dir / "clip.avi", options);
    FAIL() << ".avi passed";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("clip.avi"), std::string::npos) << error.what();
  }
  EXPECT_THROW(render::ProbeVideo(dir / "missing.mp4"), IoError);
}

TEST(RenderFapVideo, PlaysAFapWithItsAudioAndTheMouthOpensInTheVideo) {
  if (!HaveDisplay()) GTEST_SKIP();
  TempDir dir;
  // 2 s at 25 fps: closed for the first second, open_jaw 700 in the second — sent only in
  // frames 0 and 25, held in between as MPEG-4 players do.
  core::FapSequence faps(50, 25.0);
  faps.Set(0, 3, 0);
  faps.Set(25, 3, 700);
  io::WriteFap(faps, dir / "jaw.fap");
  WriteTone(dir / "speech.wav", 2.2, 16000.0);
  render::FapVideoJob job;
  job.fap = dir / "jaw.fap";
  job.audio = dir / "speech.wav";
  job.out = dir / "jaw.mp4";
  job.render.width = 320;
  job.render.height = 240;
  const render::FapVideoSummary summary = render::RenderFapVideo(ShippedModel(), job);
  EXPECT_EQ(summary.video.frames, 50);
  EXPECT_TRUE(summary.note.empty()) << summary.note;  // 0.2 s apart: no warning

  // Where the mouth is in a 320×240 front view.
  render::FaceRenderer renderer(ShippedModel(), job.render);
  const Eigen::Vector2d mouth = 0.5 * (FeaturePixel(renderer, "2.2") + FeaturePixel(renderer, "2.3"));
  const render::PixelBox box{static_cast<int>(mouth.x()) - 6, static_cast<int>(mouth.y()),
                             static_cast<int>(mouth.x()) + 6, static_cast<int>(mouth.y()) + 5};
  std::vector<double> mouth_luma;
  const render::VideoInfo info = render::ProbeVideo(job.out, [&](std::int64_t, const RgbImage& picture) {
    mouth_luma.push_back(render::MeanLuma(picture, box));
  });
  EXPECT_EQ(info.frames, 50);
  EXPECT_NEAR(info.fps, 25.0, 1e-6);
  EXPECT_EQ(info.width, 320);
  EXPECT_NEAR(info.audio_duration_s, 2.0, 1.0 / 25);
  EXPECT_NEAR(info.audio_decoded_s, 2.0, 1.0 / 25 + 1024.0 / 16000);
  ASSERT_EQ(mouth_luma.size(), 50u);
  EXPECT_LT(mouth_luma[40], mouth_luma[10] - 40.0) << "held open_jaw 700 from frame 25 on";
  EXPECT_NEAR(mouth_luma[24], mouth_luma[10], 3.0) << "closed until frame 25";

  // Audio with a channel the file does not have is refused naming the file.
  job.audio_channel = 1;
  job.out = dir / "again.mp4";
  try {
    render::RenderFapVideo(ShippedModel(), job);
    FAIL() << "channel 1 of a mono file passed";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("speech.wav"), std::string::npos) << error.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "again.mp4"));
}

TEST(ContactSheet, OneRowPerFileOneColumnPerTimeAndTheRowsDiffer) {
  if (!HaveDisplay()) GTEST_SKIP();
  TempDir dir;
  auto rng = Rng(5);
  const double smile = std::uniform_real_distribution<double>(220.0, 320.0)(rng);
  io::WriteFap(ConstantFaps(40, 25.0, {}), dir / "neutral.fap");
  io::WriteFap(ConstantFaps(40, 25.0, {{12, smile}, {13, smile}, {59, smile}, {60, smile}}), dir / "happy.fap");
  render::ContactSheetJob job;
  job.faps = {dir / "neutral.fap", dir / "happy.fap"};
  job.times_s = {0.4, 1.2, 1.6};
  job.out = dir / "sheet.png";
  job.render.width = 200;
  job.render.height = 250;
  const render::ContactSheetSummary summary = render::RenderContactSheet(ShippedModel(), job);
  EXPECT_EQ(summary.rows, 2);
  EXPECT_EQ(summary.columns, 3);
  const RgbImage sheet = render::ReadPng(job.out);
  ASSERT_EQ(sheet.width, 600);
  ASSERT_EQ(sheet.height, 500);
  // Cells below their captions: the neutral row's cells are alike, the happy row differs from it.
  auto cell = [&](int row, int column) {
    RgbImage out(200, 200);
    render::Paste(sheet, out, -column * 200, -(row * 250 + 50));
    return out;
  };
  const render::PixelBox inner{2, 0, 198, 198};
  EXPECT_LT(render::MeanAbsDifference(cell(0, 0), cell(0, 2), inner), 0.05);
  // The mouth of a cell, from a renderer of the cell's size (captions do not move the face).
  render::FaceRenderer renderer(ShippedModel(), job.render);
  const Eigen::Vector2d corners = 0.5 * (FeaturePixel(renderer, "8.3") + FeaturePixel(renderer, "8.4"));
  const int half_width = static_cast<int>(0.7 * (FeaturePixel(renderer, "8.3") - FeaturePixel(renderer, "8.4")).norm());
  const render::PixelBox mouth{static_cast<int>(corners.x()) - half_width, static_cast<int>(corners.y()) - 50 - 12,
                               static_cast<int>(corners.x()) + half_width, static_cast<int>(corners.y()) - 50 + 12};
  for (int column = 0; column < 3; ++column)
    EXPECT_GT(render::MeanAbsDifference(cell(0, column), cell(1, column), mouth), 4.0) << "smile " << smile;
  EXPECT_LT(render::MeanAbsDifference(cell(0, 1), cell(1, 1), {0, 0, 200, 40}), 0.05) << "the forehead stays";

  // A time past a file's end is refused naming the file and its length.
  job.times_s = {1.7};
  job.out = dir / "late.png";
  try {
    render::RenderContactSheet(ShippedModel(), job);
    FAIL() << "1.7 s in a 1.6 s file passed";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("neutral.fap"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("1.60 s"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace facecap::test

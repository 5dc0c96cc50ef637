// `facecap render` as a user runs it (under xvfb-run): a .fap with its audio becomes a video
// that decodes back with the .fap's rate and length; several .fap files become a contact sheet;
// the overwrite rule and bad options are refused naming what is wrong.
#include <gtest/gtest.h>

#include <cstdlib>

#include "core/fap_sequence.h"
#include "core/io/fap_file.h"
#include "render/rgb_image.h"
#include "render/video_probe.h"
#include "tests/e2e/e2e_support.h"
#include "tests/render/render_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

std::pair<int, std::string> Render(const std::string& arguments) {
  return RunCommand(Quote(FACECAP_CLI) + " render " + arguments + " 2>&1");
}

// A talking-like stream: open_jaw and the lip corners following seeded sines, only the jaw sent
// every frame (the corners every fifth, held in between by the player).
core::FapSequence Talking(std::int64_t frames, double fps, std::uint64_t salt) {
  auto rng = Rng(salt);
  const double phase = std::uniform_real_distribution<double>(0.0, 6.28)(rng);
  core::FapSequence sequence(frames, fps);
  for (std::int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / fps;
    sequence.Set(f, 3, std::max(0.0, 500.0 * std::sin(7.0 * t + phase)));
    if (f % 5 == 0)
      for (int corner : {12, 13}) sequence.Set(f, corner, 150.0 * std::sin(2.0 * t));
  }
  return sequence;
}

TEST(RenderCli, VideoWithAudioAtTheFapsRate) {
  if (!HaveDisplay()) GTEST_SKIP();
  TempDir dir;
  io::WriteFap(Talking(45, 30.0, 6), dir / "talk.fap");
  WriteTone(dir / "talk.wav", 1.5, 22050.0);
  const std::string inputs = "--fap " + Quote(dir / "talk.fap") + " --audio " + Quote(dir / "talk.wav") + " ";
  const std::string base = inputs + "--size 320x240 ";
  auto [code, output] = Render(base + "--view three-quarter --out " + Quote(dir / "talk.mp4"));
  ASSERT_EQ(code, 0) << output;
  EXPECT_NE(output.find("45 frames"), std::string::npos) << output;
  const render::VideoInfo info = render::ProbeVideo(dir / "talk.mp4");
  EXPECT_EQ(info.frames, 45);
  EXPECT_NEAR(info.fps, 30.0, 1e-6);
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 240);
  EXPECT_EQ(info.audio_codec, "aac");
  EXPECT_NEAR(info.audio_duration_s, info.video_duration_s, 1.0 / 30);

  // The overwrite rule: refused without --force before any work, naming the option and the path.
  std::tie(code, output) = Render(base + "--out " + Quote(dir / "talk.mp4"));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("--out"), std::string::npos) << output;
  EXPECT_NE(output.find("talk.mp4"), std::string::npos) << output;
  std::tie(code, output) = Render(base + "--out " + Quote(dir / "talk.mp4") + " --force");
  EXPECT_EQ(code, 0) << output;
  // Never onto an input, even with --force.
  std::tie(code, output) = Render(base + "--out " + Quote(dir / "talk.wav") + " --force");
  EXPECT_EQ(code, 1) << output;

  // Bad options name themselves.
  for (const auto& [arguments, expected] :
       std::vector<std::pair<std::string, std::string>>{{"--size 320x241", "even"},
                                                        {"--size big", "--size"},
                                                        {"--view side", "--view"},
                                                        {"--audio-channel 3", "talk.wav"}}) {
    std::tie(code, output) = Render(inputs + arguments + " --out " + Quote(dir / "bad.mp4"));
    EXPECT_EQ(code, 1) << arguments << ": " << output;
    EXPECT_NE(output.find(expected), std::string::npos) << arguments << ": " << output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.mp4"));
  std::tie(code, output) = Render("--fap " + Quote(dir / "talk.wav") + " --out " + Quote(dir / "bad.mp4"));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("talk.wav"), std::string::npos) << output;
}

TEST(RenderCli, ContactSheetOfSeveralFiles) {
  if (!HaveDisplay()) GTEST_SKIP();
  TempDir dir;
  auto rng = Rng(7);
  const double amount = std::uniform_real_distribution<double>(150.0, 250.0)(rng);
  io::WriteFap(ConstantFaps(50, 25.0, {{12, amount}, {13, amount}, {59, amount}, {60, amount}}), dir / "happy.fap");
  io::WriteFap(ConstantFaps(50, 25.0, {{12, -amount}, {13, -amount}, {31, amount}, {32, amount}}), dir / "sad.fap");
  auto [code, output] = Render("--fap " + Quote(dir / "happy.fap") + " --fap " + Quote(dir / "sad.fap") +
                               " --stills 0.5,1.0,1.5 --size 160x200 --out " + Quote(dir / "sheet.png"));
  ASSERT_EQ(code, 0) << output;
  const render::RgbImage sheet = render::ReadPng(dir / "sheet.png");
  EXPECT_EQ(sheet.width, 3 * 160);
  EXPECT_EQ(sheet.height, 2 * 200);
  // Rows of different streams differ below their captions.
  render::RgbImage top(480, 150), bottom(480, 150);
  render::Paste(sheet, top, 0, -40);
  render::Paste(sheet, bottom, 0, -240);
  EXPECT_GT(render::MeanAbsDifference(top, bottom, {0, 0, 480, 150}), 0.3) << amount;
  // A contact sheet has no sound, and a video plays one file.
  std::tie(code, output) = Render("--fap " + Quote(dir / "happy.fap") + " --stills 0.5 --audio " + Quote(dir / "happy.fap") +
                                  " --out " + Quote(dir / "x.png"));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("--audio"), std::string::npos) << output;
  std::tie(code, output) = Render("--fap " + Quote(dir / "happy.fap") + " --fap " + Quote(dir / "sad.fap") + " --out " +
                                  Quote(dir / "x.mp4"));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("--stills"), std::string::npos) << output;
  std::tie(code, output) = Render("--fap " + Quote(dir / "happy.fap") + " --stills 0.5,9 --out " + Quote(dir / "x.png"));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("happy.fap"), std::string::npos) << output;
}

}  // namespace
}  // namespace facecap::test

#include "tests/render/render_test_support.h"

#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>

#include "core/audio_track.h"
#include "core/io/audio_file.h"

namespace facecap::test {

const face::FaceModel& ShippedModel() {
  static const face::FaceModel model = face::LoadFaceModel(face::ShippedFaceDir());
  return model;
}

bool HaveDisplay() {
  const char* display = std::getenv("DISPLAY");
  if (display != nullptr && *display != '\0') return true;
  ADD_FAILURE() << "no X display: run the render tests under xvfb-run -a -s \"-screen 0 1280x800x24\" "
                   "(./run.sh test does)";
  return false;
}

Eigen::Vector2d FeaturePixel(const render::FaceRenderer& renderer, const std::string& id) {
  const int vertex = ShippedModel().rig.FeaturePointVertex(id);
  EXPECT_GE(vertex, 0) << id;
  return renderer.PixelOf(ShippedModel().mesh.vertices[static_cast<std::size_t>(std::max(vertex, 0))]);
}

render::PixelBox BoxAround(const Eigen::Vector2d& centre, int half) {
  const int x = static_cast<int>(std::lround(centre.x())), y = static_cast<int>(std::lround(centre.y()));
  return {x - half, y - half, x + half, y + half};
}

core::FapSequence ConstantFaps(std::int64_t frames, double fps, const std::map<int, double>& values) {
  core::FapSequence sequence(frames, fps);
  sequence.name = "test";
  for (std::int64_t f = 0; f < frames; ++f)
    for (const auto& [id, value] : values) sequence.Set(f, id, value);
  return sequence;
}

void WriteTone(const std::filesystem::path& path, double seconds, double rate_hz, double frequency_hz) {
  core::AudioTrack audio(1, static_cast<std::int64_t>(std::llround(seconds * rate_hz)), rate_hz);
  for (std::int64_t i = 0; i < audio.frame_count(); ++i)
    audio.samples(i, 0) = static_cast<float>(0.3 * std::sin(2.0 * M_PI * frequency_hz * static_cast<double>(i) / rate_hz));
  io::WriteAudio(audio, path, io::AudioEncoding::kPcm16, false);
}

}  // namespace facecap::test

// The talking head's renderer at 640×480: frames per second (items/s) for a picture (deform,
// normals, offscreen VTK draw, read back) without anti-aliasing, with FXAA (the default) and
// with 4 / 8 multisamples, and with H.264 encoding into an MP4 as `facecap render` does. Needs an X display:
//   xvfb-run -a -s "-screen 0 1280x800x24" build/bin/bench_render
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <unistd.h>

#include "face/face_model.h"
#include "render/face_renderer.h"
#include "render/video_writer.h"

namespace {

using facecap::face::FapValues;

const facecap::face::FaceModel& Model() {
  static const facecap::face::FaceModel model = facecap::face::LoadFaceModel(facecap::face::ShippedFaceDir());
  return model;
}

// Speech-like frames: jaw, lips and brows moving (seeded).
std::vector<FapValues> Frames(int count) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> value(-200.0, 200.0), jaw(0.0, 600.0);
  std::vector<FapValues> frames(static_cast<std::size_t>(count), FapValues::Zero());
  for (FapValues& frame : frames) {
    frame[2] = jaw(rng);
    for (int id : {4, 5, 6, 7, 12, 13, 31, 32, 51, 52, 59, 60}) frame[id - 1] = value(rng);
  }
  return frames;
}

std::unique_ptr<facecap::render::FaceRenderer> MakeRenderer(benchmark::State& state, int multisamples, bool fxaa) {
  try {
    facecap::render::RequireDisplay();
  } catch (const std::exception& error) {
    state.SkipWithError(error.what());
    return nullptr;
  }
  facecap::render::RenderSettings settings;
  settings.width = 640;
  settings.height = 480;
  settings.multisamples = multisamples;
  settings.fxaa = fxaa;
  auto renderer = std::make_unique<facecap::render::FaceRenderer>(Model(), settings);
  facecap::render::RgbImage warm_up;  // the first frame compiles the shaders
  renderer->Render(FapValues::Zero(), warm_up);
  return renderer;
}

void BM_RenderFrame(benchmark::State& state) {
  auto renderer = MakeRenderer(state, static_cast<int>(state.range(0)), state.range(1) != 0);
  if (!renderer) return;
  const std::vector<FapValues> frames = Frames(64);
  facecap::render::RgbImage image;
  std::size_t k = 0;
  for (auto _ : state) {
    renderer->Render(frames[k++ % frames.size()], image);
    benchmark::DoNotOptimize(image.pixels.data());
  }
  state.SetItemsProcessed(state.iterations());  // frames
}
BENCHMARK(BM_RenderFrame)
    ->ArgNames({"multisamples", "fxaa"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({4, 0})
    ->Args({8, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_RenderAndEncode(benchmark::State& state) {
  const facecap::render::RenderSettings defaults;  // what `facecap render` uses
  auto renderer = MakeRenderer(state, defaults.multisamples, defaults.fxaa);
  if (!renderer) return;
  const std::vector<FapValues> frames = Frames(64);
  const auto path = std::filesystem::temp_directory_path() / ("bench_render_" + std::to_string(getpid()) + ".mp4");
  facecap::render::VideoOptions options;
  options.width = 640;
  options.height = 480;
  auto writer = std::make_unique<facecap::render::VideoWriter>(path, options);
  facecap::render::RgbImage image;
  std::size_t k = 0;
  for (auto _ : state) {
    renderer->Render(frames[k++ % frames.size()], image);
    writer->Write(image);
  }
  writer->Finish();
  std::filesystem::remove(path);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderAndEncode)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

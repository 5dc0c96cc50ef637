// facecap-studio figures (issue 7): opening a one-hour take (216 000 frames × 29 markers at 60 Hz)
// the way the studio does (LoadTakeData: take.json, markers.c3d, saved flags — what is on screen
// when the take opens — and prep's head frame, which the studio computes in a second job), and
// the per-frame update of the 3D view for 300 markers (frame geometry, VTK scene,
// and a full render of the GL widget), against the 60 fps budget of 16.7 ms.
// The graph pane (viewer/graph_pane.h) painting an hour-long take at 1 280 px: two markers overlaid,
// four plots; after a view change (column envelopes recomputed) and for a cursor move (cached).
// Needs a display for the render benchmark: run as `xvfb-run -a build/bin/bench_viewer`.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

#include <unistd.h>

#include <QApplication>

#include "bench/generated_take.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/marker_layout.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "viewer/frame_geometry.h"
#include "viewer/graph_pane.h"
#include "viewer/studio_context.h"
#include "viewer/marker_scene.h"
#include "viewer/take_document.h"
#include "viewer/vtk_gl_widget.h"

namespace {

namespace fs = std::filesystem;
using namespace facecap;

constexpr std::int64_t kHourFrames = 216000;

// A session folder with one simulated take tiled to an hour (real face motion, so the head frame
// has work to do), and a take from bench/generated_take.h renamed to the paper29 markers.
struct HourSession {
  fs::path dir;
  prep::SessionContext context;
  HourSession() {
    dir = fs::temp_directory_path() / ("facecap-bench-viewer-" + std::to_string(::getpid()));
    sim::SimulationOptions options;
    options.out_dir = dir;
    options.sentences = 1;
    options.emotions = {core::Emotion::kNeutral};
    sim::Simulate(options);
    const fs::path take_dir = dir / "takes" / "s001-neutral-1";
    const core::Take take = io::ReadC3d(take_dir / "markers.c3d");
    core::Take hour(take.marker_names, kHourFrames, take.rate_hz);
    for (std::int64_t f = 0; f < kHourFrames; ++f) {
      // Back and forth through the capture so the tiles join without jumps.
      const std::int64_t period = 2 * (take.frame_count() - 1);
      std::int64_t k = f % period;
      if (k >= take.frame_count()) k = period - k;
      hour.positions.row(f) = take.positions.row(k);
      hour.residuals.row(f) = take.residuals.row(k);
      hour.camera_masks.row(f) = take.camera_masks.row(k);
      hour.flags.row(f) = take.flags.row(k);
    }
    WriteTakeFolder("hour-face", hour, take_dir / "take.json");
    bench::GeneratedTakeSpec spec;
    spec.markers = 29;
    spec.rate_hz = 60.0;
    spec.analog_channels = 0;
    core::Take generated = bench::GenerateTake(spec);
    generated.marker_names = take.marker_names;
    WriteTakeFolder("hour-generated", generated, take_dir / "take.json");
    context = prep::LoadSessionContext(dir);
  }
  ~HourSession() {
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
  void WriteTakeFolder(const std::string& id, const core::Take& take, const fs::path& template_json) {
    fs::create_directories(dir / "takes" / id);
    io::WriteC3d(take, dir / "takes" / id / "markers.c3d");
    core::TakeInfo info = core::TakeInfo::Load(template_json);
    info.take_id = id;
    info.frames = take.frame_count();
    info.Save(dir / "takes" / id / "take.json");
  }
};

HourSession& Session() {
  static HourSession session;
  return session;
}

void BM_OpenHourTake(benchmark::State& state) {
  const bool head = state.range(0) != 0;
  const char* id = state.range(1) != 0 ? "hour-face" : "hour-generated";
  HourSession& session = Session();
  for (auto _ : state) {
    viewer::TakeData take = viewer::LoadTakeData(session.context, id, {.head_frame = head});
    benchmark::DoNotOptimize(take.lab.positions.data());
    if (take.frames() != kHourFrames) state.SkipWithError("wrong frame count");
  }
  state.counters["frames"] = static_cast<double>(kHourFrames);
  state.counters["markers"] = 29;
}
BENCHMARK(BM_OpenHourTake)->ArgNames({"head", "face"})->Args({0, 0})->Args({0, 1})->Args({1, 1})
    ->Unit(benchmark::kMillisecond)->Iterations(3);

// 300 markers (bench/generated_take.h), 10 s at 60 Hz; frame geometry + scene update per frame.
struct ManyMarkers {
  viewer::TakeData take;
  ManyMarkers() {
    bench::GeneratedTakeSpec spec;
    spec.markers = 300;
    spec.rate_hz = 60.0;
    spec.seconds = 10.0;
    spec.analog_channels = 0;
    take.lab = bench::GenerateTake(spec);
    take.id = "many";
    take.roles.assign(300, core::MarkerRole::kOther);
    take.layout_index.assign(300, -1);
  }
};

void BM_FrameGeometry300(benchmark::State& state) {
  static ManyMarkers many;
  viewer::FramePoints points;
  std::int64_t f = 0;
  for (auto _ : state) {
    viewer::ComputeFramePoints(many.take, f++ % many.take.frames(), viewer::CoordinateFrame::kLab, points);
    benchmark::DoNotOptimize(points.positions.data());
  }
}
BENCHMARK(BM_FrameGeometry300)->Unit(benchmark::kMicrosecond);

// Geometry and the VTK scene update without rendering: the studio's own CPU work per frame.
void BM_SceneUpdate300(benchmark::State& state) {
  static ManyMarkers many;
  viewer::VtkGlWidget widget;
  viewer::MarkerScene scene(widget.renderer());
  scene.SetTake(&many.take, nullptr);
  viewer::SceneOptions options;
  options.trails = state.range(0) != 0;
  viewer::FramePoints points;
  std::int64_t f = 0;
  for (auto _ : state) {
    viewer::ComputeFramePoints(many.take, f++ % many.take.frames(), viewer::CoordinateFrame::kLab, points);
    scene.Update(points, 7, options);
  }
}
BENCHMARK(BM_SceneUpdate300)->ArgNames({"trails"})->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The whole frame update of the 3D view: geometry, VTK scene update and a synchronous render of
// the widget (VTK render, read-back and the paint into the window), with labels and trails optional.
void BM_FrameRender300(benchmark::State& state) {
  static ManyMarkers many;
  viewer::VtkGlWidget widget;
  widget.resize(960, 640);
  widget.show();
  viewer::MarkerScene scene(widget.renderer());
  scene.SetTake(&many.take, nullptr);
  viewer::SceneOptions options;
  options.trails = state.range(0) != 0;
  options.labels = state.range(1) != 0;
  viewer::FramePoints points;
  viewer::ComputeFramePoints(many.take, 0, viewer::CoordinateFrame::kLab, points);
  scene.Update(points, -1, options);
  scene.ResetCamera(points);
  for (int i = 0; i < 5; ++i) {
    widget.repaint();
    QApplication::processEvents();
  }
  std::int64_t f = 0;
  for (auto _ : state) {
    viewer::ComputeFramePoints(many.take, f++ % many.take.frames(), viewer::CoordinateFrame::kLab, points);
    scene.Update(points, 7, options);
    widget.repaint();
    QApplication::processEvents();
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FrameRender300)->ArgNames({"trails", "labels"})->Args({0, 0})->Args({1, 0})->Args({0, 1})
    ->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

// An hour at 60 Hz of 29 generated markers (with gaps), two of them in the graph pane at 1280 px.
void BM_GraphPaintHour(benchmark::State& state) {
  const bool view_change = state.range(0) != 0;
  viewer::StudioContext context;
  bench::GeneratedTakeSpec spec;
  spec.markers = 29;
  spec.rate_hz = 60.0;
  spec.analog_channels = 0;
  viewer::TakeData take;
  take.id = "hour";
  take.synthetic = true;
  take.lab = bench::GenerateTake(spec);
  take.roles.assign(29, core::MarkerRole::kOther);
  take.layout_index.assign(29, -1);
  context.ShowTake(std::move(take));
  viewer::GraphPane pane(&context);
  pane.resize(1280 + 20, 480);
  pane.show();
  context.SelectMarker(0);
  pane.AddMarker(QString::fromStdString(context.take()->lab.marker_names[1]));
  QApplication::processEvents();
  if (pane.plots()->Trace(viewer::GraphAxis::kX, 0).points.empty()) state.SkipWithError("nothing plotted");
  const double duration = context.duration_s();
  std::int64_t i = 0;
  for (auto _ : state) {
    ++i;
    // A view change shifts the whole take by one frame either way: every envelope is recomputed.
    if (view_change) context.SetViewRange((i % 2) / 60.0, duration - ((i + 1) % 2) / 60.0);
    else context.SetFrame(i % context.take()->frames());
    pane.plots()->repaint();
  }
  state.counters["frames"] = static_cast<double>(context.take()->frames());
  state.counters["columns"] = pane.plots()->PlotRect(viewer::GraphAxis::kX).width();
}
BENCHMARK(BM_GraphPaintHour)->ArgNames({"view_change"})->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  viewer::SetDefaultSurfaceFormat();
  QApplication app(argc, argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

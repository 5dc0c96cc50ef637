// FAP deformation of the shipped talking-head face (data/faces/mediapipe, ~16 000 triangles):
// frames per second (items/s) with all 68 FAPs set on one core, the goal being >= 2 000, and the
// one-off cost of deriving the weight maps from the rig.
#include <benchmark/benchmark.h>

#include <random>

#include "face/face_deformer.h"
#include "face/face_model.h"

namespace {

using facecap::face::FaceDeformer;
using facecap::face::FapValues;

const facecap::face::FaceModel& Model() {
  static const facecap::face::FaceModel model = facecap::face::LoadFaceModel(facecap::face::ShippedFaceDir());
  return model;
}

const FaceDeformer& Deformer() {
  static const FaceDeformer deformer(Model().mesh, Model().rig);
  return deformer;
}

// Frames with every FAP 3..68 set (speech-sized values: ±300 FAPU, angles ±0.1 rad), seeded.
std::vector<FapValues> Frames(int count) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> value(-300.0, 300.0), angle(-10000.0, 10000.0);
  std::vector<FapValues> frames(static_cast<std::size_t>(count));
  for (FapValues& frame : frames)
    for (int id = 1; id <= 68; ++id) {
      const bool rotation = (id >= 23 && id <= 26) || (id >= 47 && id <= 50);
      frame[id - 1] = id <= 2 ? 0.0 : rotation ? angle(rng) : value(rng);
    }
  return frames;
}

void BM_DeformAllFaps(benchmark::State& state) {
  const FaceDeformer& deformer = Deformer();
  const std::vector<FapValues> frames = Frames(64);
  Eigen::Matrix3Xf vertices = deformer.neutral();
  std::size_t k = 0;
  for (auto _ : state) {
    deformer.Deform(frames[k++ % frames.size()], vertices);
    benchmark::DoNotOptimize(vertices.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());  // frames
  state.counters["vertices"] = static_cast<double>(deformer.neutral().cols());
  state.counters["triangles"] = static_cast<double>(Model().mesh.triangle_count());
  state.counters["weights"] = static_cast<double>(deformer.weight_count());
}
BENCHMARK(BM_DeformAllFaps)->Unit(benchmark::kMicrosecond);

void BM_BuildDeformer(benchmark::State& state) {
  for (auto _ : state) {
    FaceDeformer deformer(Model().mesh, Model().rig);
    benchmark::DoNotOptimize(&deformer);
  }
}
BENCHMARK(BM_BuildDeformer)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

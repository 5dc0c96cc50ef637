// The per-frame prep stages one at a time, at the paper's scale (525 takes × ~220 frames), on a
// small simulated session tiled up (the stages are per frame or per take, so a tiled session
// measures them). These figures used to be wall-clock assertions in tests/prep; speed belongs
// here, where a busy machine makes a number worse instead of a test red.
//   BM_HeadFrame:      RunHeadFrame on one take of 525 × 220 frames (goal: < 1 s).
//   BM_GapFillFilter:  RunGapFill + RunFilter on 525 takes (copies of 10 real ones; goal: < 8 s,
//                      measured 1.2–1.9 s on 2 busy cores when it was a test).
//   BM_SyncScan:       edge detection + pulse trains over 600 s of 48 kHz sync (goal: < 2 s).
#include <algorithm>
#include <filesystem>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "prep/gap_fill.h"
#include "prep/filter.h"
#include "prep/head_frame.h"
#include "prep/pipeline.h"
#include "prep/sync_detect.h"
#include "sim/simulator.h"
#include "sim/sync_signal.h"

namespace {

namespace fs = std::filesystem;
using facecap::prep::PrepTake;
using facecap::prep::SessionContext;

constexpr int kPaperTakes = 525;
constexpr std::int64_t kPaperTakeFrames = 220;

fs::path simulated_session;  // removed at exit when a benchmark made it

const fs::path& Session() {
  fs::path& path = simulated_session;
  if (path.empty()) {
    path = fs::temp_directory_path() / ("facecap_bench_prep_stages_" + std::to_string(std::random_device{}()));
    facecap::sim::SimulationOptions options;
    options.out_dir = path;
    options.sentences = 2;
    options.seed = 7;
    facecap::sim::Simulate(options);
  }
  return path;
}

std::vector<std::string> TakeIds() {
  std::vector<std::string> ids;
  for (const auto& entry : fs::directory_iterator(Session() / "takes")) ids.push_back(entry.path().filename().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

void BM_HeadFrame(benchmark::State& state) {
  const SessionContext context = facecap::prep::LoadSessionContext(Session());
  const PrepTake source = facecap::prep::LoadPrepTake(context, TakeIds().front(), false);
  const std::int64_t frames = kPaperTakes * kPaperTakeFrames;
  PrepTake big = source;
  big.lab.ResizeFrames(frames);
  for (std::int64_t f = source.lab.frame_count(); f < frames; ++f) {
    const std::int64_t from = f % source.lab.frame_count();
    big.lab.positions.row(f) = source.lab.positions.row(from);
    big.lab.flags.row(f) = source.lab.flags.row(from);
  }
  for (auto _ : state) {
    PrepTake take = big;
    benchmark::DoNotOptimize(facecap::prep::RunHeadFrame(take, context, {}));
  }
  state.counters["frames"] = static_cast<double>(frames);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_GapFillFilter(benchmark::State& state) {
  const SessionContext context = facecap::prep::LoadSessionContext(Session());
  std::vector<PrepTake> takes;
  for (const std::string& id : TakeIds()) {
    PrepTake take = facecap::prep::LoadPrepTake(context, id, false);
    facecap::prep::RunHeadFrame(take, context, {});
    takes.push_back(std::move(take));
  }
  for (auto _ : state)
    for (int t = 0; t < kPaperTakes; ++t) {
      PrepTake take = takes[static_cast<std::size_t>(t) % takes.size()];
      facecap::prep::RunGapFill(take, context, {});
      facecap::prep::RunFilter(take, context, {});
    }
  state.counters["takes"] = kPaperTakes;
}

void BM_SyncScan(benchmark::State& state) {
  const double rate = 48000, period = 1.0 / 60;
  const auto samples = static_cast<std::int64_t>(600 * rate);
  std::vector<double> times;
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 6000; ++k) times.push_back(10 + c * 140 + k * period);
  std::vector<float> sync(static_cast<std::size_t>(samples), 0.0f);
  facecap::sim::SyncSignalOptions signal;
  facecap::sim::AddFramePulses(times, period, rate, signal, sync);
  std::mt19937_64 rng(5);
  facecap::sim::ApplyRecorderChain(rate, signal, rng, sync);
  std::vector<float> interleaved(2 * sync.size(), 0.0f);
  for (std::size_t i = 0; i < sync.size(); ++i) interleaved[2 * i + 1] = sync[i];
  std::size_t trains = 0;
  for (auto _ : state) {
    const facecap::prep::EdgeScan scan = facecap::prep::DetectEdges(facecap::prep::ChannelView(interleaved.data() + 1, samples, 2));
    trains = facecap::prep::GroupPulseTrains(
                 facecap::prep::LeadingEdges(scan.edges, facecap::prep::DetectPolarity(scan.edges, rate * period)),
                 rate * period, 16)
                 .size();
  }
  state.counters["trains"] = static_cast<double>(trains);  // 4 expected
}

}  // namespace

BENCHMARK(BM_HeadFrame)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GapFillFilter)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SyncScan)->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (!simulated_session.empty()) std::filesystem::remove_all(simulated_session);
}

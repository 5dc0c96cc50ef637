// Simulating a paper-scale session: 7 emotions × 75 sentences with one session-long audio file,
// written to disk (goal: under 60 s on 2 cores). Also a small session for quick comparisons.
#include <filesystem>
#include <random>

#include <benchmark/benchmark.h>

#include "sim/simulator.h"

namespace {

void RunSession(benchmark::State& state, int sentences, int emotions) {
  const auto dir = std::filesystem::temp_directory_path() / ("facecap_bench_sim_" + std::to_string(std::random_device{}()));
  facecap::sim::SimulationOptions options;
  options.out_dir = dir;
  options.sentences = sentences;
  options.emotions.resize(static_cast<std::size_t>(emotions));
  double takes = 0;
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    const auto summary = facecap::sim::Simulate(options);
    takes += summary.takes;
    state.counters["capture_s"] = summary.capture_seconds;
    state.counters["audio_s"] = summary.audio_seconds;
  }
  state.counters["takes_per_s"] = benchmark::Counter(takes, benchmark::Counter::kIsRate);
  std::filesystem::remove_all(dir);
}

void BM_SimulatePaperSession(benchmark::State& state) { RunSession(state, 75, 7); }
void BM_SimulateSmallSession(benchmark::State& state) { RunSession(state, 5, 7); }

}  // namespace

BENCHMARK(BM_SimulatePaperSession)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_SimulateSmallSession)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK_MAIN();

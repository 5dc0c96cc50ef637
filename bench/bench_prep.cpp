// Prep from raw takes to corpus.h5 on simulated sessions of 5, 20 and 80 sentences × 7 emotions
// (35, 140 and 560 takes: 1×, 4×, 16×; the last is larger than the paper's 7 × 75). Goal (issue
// 5): a paper-scale session in under 10 s on 2 cores, cost linear in frames. The sessions are
// simulated once per run (not timed).
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <random>

#include <benchmark/benchmark.h>

#include "prep/pipeline.h"
#include "sim/simulator.h"

namespace {

const std::filesystem::path& Session(int sentences) {
  static std::map<int, std::filesystem::path> sessions;
  auto& path = sessions[sentences];
  if (path.empty()) {
    path = std::filesystem::temp_directory_path() /
           ("facecap_bench_prep_" + std::to_string(sentences) + "_" + std::to_string(std::random_device{}()));
    facecap::sim::SimulationOptions options;
    options.out_dir = path;
    options.sentences = sentences;
    facecap::sim::Simulate(options);
    // Let the freshly written session reach the disk first: otherwise prep's fsyncs wait for the
    // simulator's gigabyte of dirty audio pages and the figure measures the page cache.
    ::sync();
  }
  return path;
}

void BM_PrepSession(benchmark::State& state) {
  const auto& session = Session(static_cast<int>(state.range(0)));
  double frames = 0, seconds = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const facecap::prep::PrepReport report = facecap::prep::RunPrep(session, {});
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    frames = 0;
    int ok = 0;
    for (const auto& take : report.takes) {
      frames += static_cast<double>(take.frames);
      ok += take.ok ? 1 : 0;
    }
    state.counters["takes"] = static_cast<double>(report.takes.size());
    state.counters["takes_ok"] = ok;
    state.counters["frames"] = frames;
  }
  state.counters["us_per_frame"] = frames > 0 ? 1e6 * seconds / frames : 0.0;
}

}  // namespace

BENCHMARK(BM_PrepSession)->Arg(5)->Arg(20)->Arg(80)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK_MAIN();

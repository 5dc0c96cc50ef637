// Prep from raw takes to corpus.h5 on simulated sessions of 5, 20, 80 and 300 sentences × 7
// emotions (35, 140, 560 and 2 100 takes: 1×, 4×, 16×, 60×; the paper's is 7 × 75 = 525). Goal
// (issues 5, 16): the paper-scale session in under 10 s on 2 cores, cost linear in frames
// (us_per_frame stays flat). Counters say where the time goes (PrepReport::timing): wall_* are the
// phases' wall seconds (local = load and head frame; clean = the session's slide gains, head frame
// again where references slid, gaps and filter; sync_fit; per_take = sync cut, labels, faps,
// take.json; export; flush), sum_* each stage's seconds summed over the takes (they run side
// by side, so a phase's sums reach threads × its wall). The sessions are simulated once per run
// (not timed); beyond the 80 shipped prompts the sentences repeat under new ids. The 2 100-take
// session is 4 GB on disk (a 2.6 GB session recording) and takes minutes to simulate: run it on
// its own with --benchmark_filter=BM_PrepSession/300.
// BM_LtcPaperSession: the sync stage alone on the paper-scale LTC session (`facecap simulate
// --sentences 75 --emotions all --seed 5 --sync ltc`, session audio = 0 or per-take = 1), with how
// many takes it synced and their offset error against truth/<take>/sync.json. Simulating it takes
// about a minute and prep about half of that, too long for ctest; tests/prep/sync_ltc_test.cpp
// covers 50 small sessions instead.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include <benchmark/benchmark.h>

#include "core/speech/prompts.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"

namespace {

std::map<int, std::filesystem::path> sessions;  // removed at exit

// The shipped prompts, repeated under new ids (s081, …) up to `sentences`.
std::filesystem::path RepeatedPrompts(int sentences, const std::filesystem::path& file) {
  const std::vector<facecap::core::Prompt> shipped = facecap::core::DefaultPrompts();
  std::ofstream out(file);
  for (int s = 0; s < sentences; ++s) {
    char id[16];
    std::snprintf(id, sizeof id, "s%03d", s + 1);
    out << id << '\t' << shipped[static_cast<std::size_t>(s) % shipped.size()].text << '\n';
  }
  return file;
}

const std::filesystem::path& Session(int sentences) {
  auto& path = sessions[sentences];
  if (path.empty()) {
    path = std::filesystem::temp_directory_path() /
           ("facecap_bench_prep_" + std::to_string(sentences) + "_" + std::to_string(std::random_device{}()));
    facecap::sim::SimulationOptions options;
    options.out_dir = path;
    options.sentences = sentences;
    if (sentences > static_cast<int>(facecap::core::DefaultPrompts().size()))
      options.prompts_file = RepeatedPrompts(sentences, path.string() + ".prompts.tsv");
    facecap::sim::Simulate(options);
    // Let the freshly written session reach the disk first: otherwise prep's fsyncs wait for the
    // simulator's gigabyte of dirty audio pages and the figure measures the page cache.
    ::sync();
  }
  return path;
}

// "wall 3 sync fit" → "wall_sync_fit", "stage take.json" → "sum_take_json".
std::string CounterName(const std::string& timing) {
  static const std::map<std::string, std::string> phases = {
      {"1", "local"}, {"2", "clean"}, {"3", "sync_fit"}, {"4", "per_take"}, {"5", "export"}, {"6", "flush"}};
  if (timing.rfind("wall ", 0) == 0) {
    const auto found = phases.find(timing.substr(5, timing.find(' ', 5) - 5));
    return "wall_" + (found != phases.end() ? found->second : timing.substr(5));
  }
  std::string name = "sum_" + timing.substr(timing.find(' ') + 1);
  for (char& c : name)
    if (c == ' ' || c == '.') c = '_';
  return name;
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
    for (const auto& [name, phase_seconds] : report.timing) state.counters[CounterName(name)] = phase_seconds;
  }
  state.counters["us_per_frame"] = frames > 0 ? 1e6 * seconds / frames : 0.0;
}

void BM_LtcPaperSession(benchmark::State& state) {
  const bool per_take = state.range(0) != 0;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("facecap_bench_ltc_" + std::to_string(per_take) + "_" + std::to_string(std::random_device{}()));
  facecap::sim::SimulationOptions options;
  options.out_dir = dir;
  options.seed = 5;
  options.sync = facecap::sim::SyncMode::kLtc;
  options.audio = per_take ? facecap::sim::AudioMode::kPerTake : facecap::sim::AudioMode::kSession;
  facecap::sim::Simulate(options);
  ::sync();
  facecap::prep::PrepOptions prep;
  prep.stages = {facecap::prep::Stage::kSync};
  for (auto _ : state) {
    const facecap::prep::PrepReport report = facecap::prep::RunPrep(dir, prep);
    int fitted = 0, synced = 0;
    double worst = 0, sum = 0;
    for (const auto& take : report.takes) {
      if (!take.ok || !take.stages.contains("sync")) continue;
      std::ifstream in(dir / "truth" / take.id / "sync.json");
      const double truth = nlohmann::json::parse(in)["offset_s"].get<double>();
      const double error = 1e6 * (take.stages["sync"]["offset_s"].get<double>() - truth);
      ++fitted;
      synced += std::abs(error) <= 50 ? 1 : 0;
      worst = std::max(worst, std::abs(error));
      sum += error;
    }
    state.counters["takes"] = static_cast<double>(report.takes.size());
    state.counters["takes_synced"] = synced;  // offset within 50 µs of the truth
    state.counters["max_offset_error_us"] = worst;
    state.counters["mean_offset_error_us"] = fitted > 0 ? sum / fitted : 0.0;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace

BENCHMARK(BM_PrepSession)->Arg(5)->Arg(20)->Arg(80)->Arg(300)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_LtcPaperSession)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const auto& [sentences, path] : sessions) {
    std::error_code error;
    std::filesystem::remove_all(path, error);
    std::filesystem::remove(path.string() + ".prompts.tsv", error);
  }
}

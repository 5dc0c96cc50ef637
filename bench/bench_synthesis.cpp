// `facecap synth --labels` end to end (issue 16 goal: ≥ 10 000× real time for an hour of labels):
// the label file read and mapped to segments, the synthesis, the .fap and the C3D written — the
// workflow the CLI runs (SetSegmentsFromLabels, RunSynthesis, WriteSynthesisFiles), each stage
// timed on its own so the output says where the time goes. The model is the neutral model of a
// small simulated corpus (or FACECAP_BENCH_MODEL); the labels are an hour of random espeak-sv
// phones of 50–150 ms with a pause now and then, written as a Praat TextGrid.
//
// What the figures mean: "kernel" is RunSynthesis (labels already read: plan, pruning bounds,
// tiles, FAPs from the scores); "end to end" is the label file read, RunSynthesis and the .fap and
// C3D written (WriteSynthesisFiles), as `facecap synth --labels` does. x_real_time* are wall time
// with `threads` threads (every core the process sees); x_real_time*_per_cpu_s divide by the CPU
// seconds of all threads instead (per core: what one core would do, less the other jobs' load on
// a shared machine). Run with --benchmark_repetitions=5 for best ("min") and median of 5 runs.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <vector>

#include <sys/resource.h>

#include <benchmark/benchmark.h>

#include "core/io/registry.h"
#include "core/parallel.h"
#include "core/speech/viseme_map.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "training/synthesis_output.h"
#include "training/trainer.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const fs::path& WorkDir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("facecap_bench_synthesis_" + std::to_string(std::random_device{}()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

const facecap::train::Model& NeutralModel() {
  static const facecap::train::Model model = [] {
    if (const char* file = std::getenv("FACECAP_BENCH_MODEL")) return facecap::train::LoadModel(file);
    facecap::sim::SimulationOptions options;
    options.out_dir = WorkDir() / "session";
    options.sentences = 12;
    options.emotions = {facecap::core::Emotion::kNeutral};
    facecap::sim::Simulate(options);
    facecap::prep::RunPrep(options.out_dir, {});
    auto models = facecap::train::TrainModels(facecap::prep::ReadCorpus(options.out_dir / "corpus.h5"), {});
    return models.front();
  }();
  return model;
}

// `seconds` of random phones as a TextGrid with a words tier (as an aligner writes) and a phones tier.
fs::path LabelFile(double seconds) {
  const fs::path path = WorkDir() / ("labels_" + std::to_string(static_cast<int>(seconds)) + ".TextGrid");
  if (fs::exists(path)) return path;
  const facecap::core::VisemeMap map = facecap::core::VisemeMap::Default();
  std::vector<std::string> phones;
  for (const char* phone : {"p", "b", "m", "f", "v", "t", "d", "n", "s", "l", "r", "k", "g", "h", "j", "i:", "e:", "E",
                            "y:", "u:", "o:", "A:", "a", "@"})
    if (map.Lookup(facecap::core::PhoneSet::kEspeakSwedish, phone)) phones.emplace_back(phone);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> length(0.05, 0.15);
  std::uniform_int_distribution<std::size_t> pick(0, phones.size() - 1);
  facecap::core::LabelTier tier{"phones", facecap::core::TierKind::kInterval, 0.0, seconds, {}, {}};
  facecap::core::LabelTier words{"words", facecap::core::TierKind::kInterval, 0.0, seconds, {}, {}};
  double t = 0.0;
  while (t < seconds - 0.3) {
    const double end = std::min(seconds - 0.3, t + length(rng));
    tier.intervals.push_back({t, end, tier.intervals.size() % 25 == 0 ? "" : phones[pick(rng)]});
    t = end;
  }
  tier.intervals.push_back({t, seconds, ""});
  for (double w = 0; w < seconds; w += 0.5) words.intervals.push_back({w, std::min(seconds, w + 0.5), "ord"});
  facecap::core::Annotation labels;
  labels.end_s = seconds;
  labels.tiers = {words, tier};
  facecap::io::WriteAnnotation(labels, path);
  return path;
}

// CPU seconds of every thread of the process so far: on a shared machine the synthesis's wall
// time carries other jobs' load, its CPU time much less.
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// Minor page faults of the process so far: in a VM each costs ~10 µs, so fresh buffers show.
double PageFaults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_minflt);
}

double Since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

void BM_SynthLabelsEndToEnd(benchmark::State& state) {
  const facecap::train::Model& model = NeutralModel();
  const double speech_s = static_cast<double>(state.range(0));
  const fs::path labels = LabelFile(speech_s);
  double synth_cpu_s = 0, best_synth_s = 1e300;
  facecap::train::SynthesisStageSeconds stages;
  double read_s = 0, synth_s = 0, write_s = 0, fap_s = 0, c3d_s = 0, markers_s = 0, total_s = 0;
  double read_cpu_s = 0, write_cpu_s = 0, total_cpu_s = 0, fap_cpu_s = 0, c3d_cpu_s = 0;
  double synth_faults = 0, write_faults = 0;
  for (auto _ : state) {
    // `facecap synth` writes new files (it replaces one only when told to): the previous
    // iteration's outputs go first, untimed, so the write is not a rename over a 100 MB file
    // (on ext4 that flushes the new file and frees the old one's blocks: 20-30 ms per file).
    for (const char* name : {"out.fap", "out.c3d", "alone.fap", "alone.c3d"}) fs::remove(WorkDir() / name);
    const auto start = Clock::now();
    const double total_cpu_start = ProcessCpuSeconds();
    facecap::train::SynthesisRequest request;
    request.model = &model;
    facecap::train::SetSegmentsFromLabels(request, labels, facecap::core::PhoneSet::kEspeakSwedish);
    read_s = Since(start);
    read_cpu_s = ProcessCpuSeconds() - total_cpu_start;
    const auto synth_start = Clock::now();
    const double cpu_start = ProcessCpuSeconds();
    const double faults_start = PageFaults();
    facecap::train::SynthesisRun run = facecap::train::RunSynthesis(request);
    synth_faults = PageFaults() - faults_start;
    synth_s = Since(synth_start);
    synth_cpu_s = ProcessCpuSeconds() - cpu_start;
    stages = run.result.seconds;
    best_synth_s = std::min(best_synth_s, synth_s);
    // The CLI's write: .fap and C3D side by side.
    const auto write_start = Clock::now();
    const double write_cpu_start = ProcessCpuSeconds();
    const double write_faults_start = PageFaults();
    facecap::train::SynthesisFiles both;
    both.fap = WorkDir() / "out.fap";
    both.markers = WorkDir() / "out.c3d";
    facecap::train::WriteSynthesisFiles(model, run, both);
    write_s = Since(write_start);
    total_s = Since(start);
    write_cpu_s = ProcessCpuSeconds() - write_cpu_start;
    write_faults = PageFaults() - write_faults_start;
    total_cpu_s = ProcessCpuSeconds() - total_cpu_start;
    // Each output alone, to say where the write time goes (not part of the total).
    facecap::train::SynthesisFiles fap_only, c3d_only;
    fap_only.fap = WorkDir() / "alone.fap";
    c3d_only.markers = WorkDir() / "alone.c3d";
    const auto fap_start = Clock::now();
    const double fap_cpu_start = ProcessCpuSeconds();
    facecap::train::WriteSynthesisFiles(model, run, fap_only);
    fap_s = Since(fap_start);
    fap_cpu_s = ProcessCpuSeconds() - fap_cpu_start;
    const auto c3d_start = Clock::now();
    const double c3d_cpu_start = ProcessCpuSeconds();
    facecap::train::WriteSynthesisFiles(model, run, c3d_only);
    c3d_s = Since(c3d_start);
    c3d_cpu_s = ProcessCpuSeconds() - c3d_cpu_start;
    const auto markers_start = Clock::now();
    const facecap::core::Take markers = facecap::train::SynthesisMarkers(model, run.result.faps);
    markers_s = Since(markers_start);
  }
  state.counters["speech_s"] = speech_s;
  state.counters["read_labels_s"] = read_s;
  state.counters["synthesis_s"] = synth_s;
  // The kernel's own stages (the last iteration; their sum is synthesis_s less the request's
  // checks and copies).
  state.counters["kernel_plan_s"] = stages.plan;
  state.counters["kernel_bounds_s"] = stages.bounds;
  state.counters["kernel_evaluate_s"] = stages.evaluate;
  state.counters["kernel_faps_s"] = stages.faps;
  state.counters["kernel_plan_cpu_s"] = stages.plan_cpu;
  state.counters["kernel_bounds_cpu_s"] = stages.bounds_cpu;
  state.counters["kernel_evaluate_cpu_s"] = stages.evaluate_cpu;
  state.counters["kernel_faps_cpu_s"] = stages.faps_cpu;
  state.counters["write_both_s"] = write_s;
  state.counters["write_fap_alone_s"] = fap_s;
  state.counters["fap_MB"] = static_cast<double>(fs::file_size(WorkDir() / "out.fap")) / 1e6;
  state.counters["write_c3d_alone_s"] = c3d_s;  // markers from FAPs included
  state.counters["markers_from_faps_s"] = markers_s;
  state.counters["x_real_time"] = speech_s / total_s;
  state.counters["x_real_time_kernel"] = speech_s / synth_s;  // the last iteration
  state.counters["x_real_time_kernel_best"] = speech_s / best_synth_s;
  state.counters["x_real_time_per_cpu_s"] = speech_s / total_cpu_s;
  state.counters["x_real_time_kernel_per_cpu_s"] = speech_s / synth_cpu_s;
  state.counters["threads"] = facecap::core::HardwareThreads();
  // CPU seconds of all threads (the last iteration): on a shared machine these carry much less of
  // the other jobs' load than the wall times above.
  state.counters["synthesis_cpu_s"] = synth_cpu_s;
  state.counters["read_labels_cpu_s"] = read_cpu_s;
  state.counters["write_both_cpu_s"] = write_cpu_s;
  state.counters["write_fap_alone_cpu_s"] = fap_cpu_s;
  state.counters["write_c3d_alone_cpu_s"] = c3d_cpu_s;
  state.counters["end_to_end_cpu_s"] = total_cpu_s;
  state.counters["synthesis_page_faults"] = synth_faults;  // the last iteration
  state.counters["write_both_page_faults"] = write_faults;
}

}  // namespace

BENCHMARK(BM_SynthLabelsEndToEnd)->Arg(600)->Arg(1200)->Arg(2400)->Arg(3600)->Unit(benchmark::kSecond)->Iterations(3)->UseRealTime()
    ->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); })
    ->ComputeStatistics("max", [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); });

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove_all(WorkDir());
}

// Training and synthesis (issue 6 goals): all 7 emotions of a paper-scale corpus (75 sentences ×
// 7 emotions, ≈ 55 fit sentences per emotion) in under 60 s on 2 cores; training time against
// corpus size (one emotion with 20, 40 and 80 sentences: 1×, 2×, 4×); synthesis at ≥ 10 000×
// real time with the paper-scale neutral model; the paper's classic quasi-Newton fit on the same
// objective beside facecap's Levenberg–Marquardt (its own loop with the targets eliminated, the
// same through Ceres with the compressed residual block and with one block per utterance, and
// variable projection). Sessions are simulated and prepared once per run (not timed).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>
#include <string>

#include <sys/resource.h>

#include <benchmark/benchmark.h>

#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "training/synthesis.h"
#include "training/trainer.h"

namespace {

namespace fs = std::filesystem;

// CPU seconds of every thread of the process so far (the fits run on the worker pool, so the
// benchmark's own CPU column, the main thread's, undercounts them).
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// A prepared corpus of `sentences` × (all emotions, or neutral only).
const facecap::prep::Corpus& Corpus(int sentences, bool all_emotions) {
  static std::map<std::pair<int, bool>, facecap::prep::Corpus> corpora;
  auto it = corpora.find({sentences, all_emotions});
  if (it != corpora.end()) return it->second;
  // FACECAP_BENCH_CORPUS: a prepared paper-scale corpus.h5 (saves simulating and prepping one).
  if (const char* file = std::getenv("FACECAP_BENCH_CORPUS"); file && sentences == 75 && all_emotions)
    return corpora.emplace(std::make_pair(sentences, all_emotions), facecap::prep::ReadCorpus(file)).first->second;
  const fs::path dir = fs::temp_directory_path() / ("facecap_bench_training_" + std::to_string(sentences) +
                                                    (all_emotions ? "_all_" : "_neutral_") + std::to_string(std::random_device{}()));
  facecap::sim::SimulationOptions options;
  options.out_dir = dir;
  options.sentences = sentences;
  if (!all_emotions) options.emotions = {facecap::core::Emotion::kNeutral};
  facecap::sim::Simulate(options);
  facecap::prep::RunPrep(dir, {});
  auto corpus = facecap::prep::ReadCorpus(dir / "corpus.h5");
  fs::remove_all(dir);
  return corpora.emplace(std::make_pair(sentences, all_emotions), std::move(corpus)).first->second;
}

// The paper-scale models, kept for the synthesis benchmark.
std::vector<facecap::train::Model>& PaperModels() {
  static std::vector<facecap::train::Model> models;
  return models;
}

// Trains the emotions one after another (each emotion's 10 component fits still share the worker
// pool), so that CPU and wall time can be given per emotion as well as in total.
void Train(benchmark::State& state, const facecap::prep::Corpus& corpus, std::vector<facecap::train::Model>* keep,
           const facecap::train::TrainOptions& options = {}) {
  double frames = 0, iterations = 0, heldout = 0, at_limit = 0, early = 0, components = 0, cpu = 0, fit_seconds = 0;
  double worst_reach = 0, long_reach = 0, sides = 0;
  for (auto _ : state) {
    std::vector<facecap::train::Model> models;
    cpu = 0;
    const std::vector<std::string> emotions = options.emotions.empty() ? corpus.Emotions() : options.emotions;
    for (const auto& emotion : emotions) {
      auto one = options;
      one.emotions = {emotion};
      const double cpu_start = ProcessCpuSeconds();
      const auto wall_start = std::chrono::steady_clock::now();
      auto trained = facecap::train::TrainModels(corpus, one);
      const double emotion_cpu = ProcessCpuSeconds() - cpu_start;
      cpu += emotion_cpu;
      if (emotions.size() > 1) {
        state.counters["cpu_s_" + emotion] = emotion_cpu;
        state.counters["wall_s_" + emotion] =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
      }
      for (auto& m : trained) models.push_back(std::move(m));
    }
    frames = iterations = heldout = at_limit = early = components = fit_seconds = worst_reach = long_reach = sides = 0;
    std::string label;  // the stop reasons, per emotion and component
    for (const auto& m : models) {
      frames += static_cast<double>(m.training.train_frames);
      heldout += m.training.validation_rmse_fapu / static_cast<double>(models.size());
      state.counters["heldout_" + m.emotion] = m.training.validation_rmse_fapu;
      double emotion_iterations = 0;
      std::string stops;  // per component: e = early stopping, i = iteration limit, c = converged
      for (const auto& c : m.components) {
        iterations += c.iterations;
        emotion_iterations += c.iterations;
        at_limit += c.stop_reason.starts_with("iteration limit") ? 1 : 0;
        early += c.stop_reason.starts_with("early stopping") ? 1 : 0;
        stops += c.stop_reason.starts_with("early stopping") ? 'e' : c.stop_reason.starts_with("iteration limit") ? 'i' : 'c';
        fit_seconds += c.seconds;
        ++components;
        // How far the fitted classes' dominance reaches (falls by kSynthesisLogWeight).
        for (int v = 0; v < c.coarticulation.class_count(); ++v) {
          if (!c.Fitted(v)) continue;
          const auto& d = c.coarticulation.dominance[static_cast<std::size_t>(v)];
          for (const double rate : {d.theta, d.phi}) {
            const double reach = facecap::train::DominanceReach(rate, d.alpha);
            worst_reach = std::max(worst_reach, reach);
            long_reach += reach > 1.0 + 1e-9 ? 1 : 0;
            ++sides;
          }
        }
      }
      if (models.size() > 1) {
        state.counters["iterations_" + m.emotion] = emotion_iterations;
        label += (label.empty() ? "" : " ") + m.emotion + ":" + stops;
      }
    }
    if (!label.empty()) state.SetLabel(label);
    state.counters["models"] = static_cast<double>(models.size());
    if (keep) *keep = std::move(models);
  }
  state.counters["components_early_stopped"] = early;     // the rest converged (function tolerance)
  state.counters["worst_reach_s"] = worst_reach;           // over the fitted classes, both sides
  state.counters["sides_reaching_past_1s"] = long_reach;   // of `dominance_sides`
  state.counters["dominance_sides"] = sides;
  state.counters["fit_frames"] = frames;
  state.counters["solver_iterations"] = iterations;
  state.counters["heldout_rmse_fapu_mean"] = heldout;       // over the emotions' validation sentences
  state.counters["components_at_iteration_limit"] = at_limit;  // the rest stopped early (held-out) or converged
  state.counters["components"] = components;
  state.counters["cpu_s_all_threads"] = cpu;  // the fair comparison on a shared machine
  // Each fit is single-threaded: its wall time per solver iteration (waits for the CPU included).
  state.counters["fit_ms_per_iteration"] = iterations > 0 ? 1e3 * fit_seconds / iterations : 0.0;
}

void BM_TrainPaperScale(benchmark::State& state) { Train(state, Corpus(75, true), &PaperModels()); }

// The paper's classic approach on the same objective (quasi-Newton on the gradient, early stopping
// on held-out sentences), given ten times the iterations: what Levenberg–Marquardt is measured against.
void BM_TrainPaperScaleQuasiNewton(benchmark::State& state) {
  facecap::train::TrainOptions options;
  options.fit.method = facecap::train::FitOptions::Method::kQuasiNewton;
  options.fit.max_iterations = 10 * options.fit.max_iterations;
  options.fit.patience = 5 * options.fit.patience;
  Train(state, Corpus(75, true), nullptr, options);
}

// Variable projection (targets solved for, Levenberg–Marquardt on the dominance alone) on the same
// objective, bounds, start, cap and early stopping.
void BM_TrainPaperScaleVariableProjection(benchmark::State& state) {
  facecap::train::TrainOptions options;
  options.fit.method = facecap::train::FitOptions::Method::kVariableProjection;
  Train(state, Corpus(75, true), nullptr, options);
}

// Ceres' Levenberg–Marquardt (the default): every utterance in one compressed residual block.
void BM_TrainPaperScaleCeres(benchmark::State& state) {
  facecap::train::TrainOptions options;
  options.fit.method = facecap::train::FitOptions::Method::kLevenbergMarquardt;
  Train(state, Corpus(75, true), nullptr, options);
}

// The same iteration with one residual block per utterance (the default before issue 16's
// compressed block): block-sparse normal equations over the utterances' Jacobians.
void BM_TrainPaperScaleCeresPerUtterance(benchmark::State& state) {
  facecap::train::TrainOptions options;
  options.fit.method = facecap::train::FitOptions::Method::kLevenbergMarquardt;
  options.fit.per_utterance_blocks = true;
  Train(state, Corpus(75, true), nullptr, options);
}

// The same without the dominance reach bound (FitOptions::max_reach_s = 0): what the bound costs
// or gains in held-out error and time.
void BM_TrainPaperScaleUnboundedReach(benchmark::State& state) {
  facecap::train::TrainOptions options;
  options.fit.max_reach_s = 0.0;
  Train(state, Corpus(75, true), nullptr, options);
}

void BM_TrainScaling(benchmark::State& state) {
  Train(state, Corpus(static_cast<int>(state.range(0)), false), nullptr);
}

void BM_Synthesise(benchmark::State& state) {
  // The neutral model of the paper-scale corpus (trained here when run on its own, or a model file
  // from FACECAP_BENCH_MODEL, which saves the minute of simulating and training when profiling).
  if (const char* file = std::getenv("FACECAP_BENCH_MODEL"); file && PaperModels().empty())
    PaperModels().push_back(facecap::train::LoadModel(file));
  if (PaperModels().empty()) PaperModels() = facecap::train::TrainModels(Corpus(75, true), {});
  const auto found = std::find_if(PaperModels().begin(), PaperModels().end(),
                                  [](const auto& m) { return m.emotion == "neutral"; });
  if (found == PaperModels().end()) return state.SkipWithError("no neutral model");
  const auto& model = *found;
  // A long random utterance: phones of 50–150 ms, a pause now and then.
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> length(0.05, 0.15);
  std::uniform_int_distribution<int> cls(1, model.corpus_class_count() - 1);
  std::vector<facecap::core::Segment> segments{{0.0, 0.3, 0}};
  double t = 0.3;
  while (t < 60.0) {
    const double end = t + length(rng);
    segments.push_back({t, end, (segments.size() % 25 == 0) ? 0 : cls(rng)});
    t = end;
  }
  segments.push_back({t, t + 0.3, 0});
  const auto frames = static_cast<std::int64_t>((t + 0.3) * model.fps);
  // Mean, median and best over the iterations: this VM pauses both vCPUs now and then, which the
  // mean carries and the median and best do not.
  std::vector<double> seconds;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    auto result = facecap::train::Synthesize(model, segments, frames);
    benchmark::DoNotOptimize(result.faps.data());
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(seconds.begin(), seconds.end());
  const double speech = static_cast<double>(frames) / model.fps;
  const double mean = std::accumulate(seconds.begin(), seconds.end(), 0.0) / static_cast<double>(seconds.size());
  state.counters["speech_s"] = speech;
  state.counters["x_real_time_mean"] = speech / mean;
  state.counters["x_real_time_median"] = speech / seconds[seconds.size() / 2];
  state.counters["x_real_time_best"] = speech / seconds.front();
}

}  // namespace

BENCHMARK(BM_TrainPaperScale)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_TrainPaperScaleQuasiNewton)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_TrainPaperScaleVariableProjection)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_TrainPaperScaleCeres)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_TrainPaperScaleCeresPerUtterance)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_TrainPaperScaleUnboundedReach)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_TrainScaling)->Arg(20)->Arg(40)->Arg(80)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Synthesise)->Unit(benchmark::kMillisecond)->Iterations(200)->UseRealTime();
BENCHMARK_MAIN();

#pragma once
// Random utterances and Cohen-Massaro parameters shared by the cost, fit and kernel tests.
#include <algorithm>
#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "core/articulation/cohen_massaro.h"
#include "training/coarticulation_cost.h"
#include "training/coarticulation_fit.h"

namespace facecap::test {

inline constexpr int kClasses = 6;

// A random utterance: contiguous segments of 40–160 ms, silence (class 0) at both ends.
inline std::vector<core::Segment> RandomSegments(std::mt19937_64& rng, int count) {
  std::uniform_real_distribution<double> length(0.04, 0.16);
  std::uniform_int_distribution<int> cls(1, kClasses - 1);
  std::vector<core::Segment> segments{{0.0, 0.3, 0}};
  double t = 0.3;
  for (int i = 0; i < count; ++i) {
    const double end = t + length(rng);
    segments.push_back({t, end, cls(rng)});
    t = end;
  }
  segments.push_back({t, t + 0.3, 0});
  return segments;
}

inline std::vector<std::int64_t> Rows(const std::vector<core::Segment>& segments, double fps) {
  std::vector<std::int64_t> rows;
  for (std::int64_t f = 0; f / fps < segments.back().end_s; ++f) rows.push_back(f);
  return rows;
}

inline core::CohenMassaroParameters TruthParameters(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> target(-40, 40), a(0.5, 2.0), rate(20, 60), alpha(0.8, 1.6);
  core::CohenMassaroParameters p;
  for (int v = 0; v < kClasses; ++v) {
    p.target.push_back(v == 0 ? 0.0 : target(rng));
    p.dominance.push_back({a(rng), rate(rng), rate(rng), alpha(rng)});
  }
  return p;
}

// An utterance plan's parameter blocks at the given parameters, as the kernels read them.
struct ParameterBlocks {
  std::vector<std::array<double, train::kClassBlockSize>> values;
  std::vector<const double*> pointers;
  ParameterBlocks(const train::UtterancePlan& plan, const core::CohenMassaroParameters& parameters)
      : values(plan.classes.size()) {
    for (std::size_t b = 0; b < plan.classes.size(); ++b) {
      const auto v = static_cast<std::size_t>(plan.classes[b]);
      train::ToBlock(parameters.target[v], parameters.dominance[v], values[b].data());
      pointers.push_back(values[b].data());
    }
  }
};

// Runs chosen to hit the tiling's edges: empty, 1–7 times (shorter than a vector), starting or
// ending exactly on a tile edge or one before/after it, long ones of [long_min, long_max] times,
// in no particular order; segment 0's run covers every time so each time has a term.
inline train::ValueRuns EdgeRuns(std::mt19937_64& rng, std::size_t segments, std::int64_t times,
                                 std::int64_t long_min = 8, std::int64_t long_max = 3 * train::kValueTileTimes) {
  constexpr std::int64_t kTile = train::kValueTileTimes;
  train::ValueRuns runs;
  std::uniform_int_distribution<std::int64_t> anywhere(0, times - 1), edge(0, times / kTile), nudge(-1, 1),
      short_length(1, 7), long_length(long_min, long_max), kind(0, 4);
  for (std::size_t i = 0; i < segments; ++i) {
    std::int64_t first = 0, length = times;
    switch (i == 0 ? -1 : kind(rng)) {
      case -1: break;
      case 0: first = anywhere(rng), length = 0; break;
      case 1: first = anywhere(rng), length = short_length(rng); break;
      case 2: first = std::clamp<std::int64_t>(edge(rng) * kTile + nudge(rng), 0, times - 1), length = long_length(rng); break;
      case 3: length = long_length(rng), first = std::clamp<std::int64_t>(edge(rng) * kTile + nudge(rng) - length, 0, times - 1); break;
      default: first = anywhere(rng), length = long_length(rng); break;
    }
    length = std::min(length, times - first);
    runs.first.push_back(first);
    runs.length.push_back(length);
    runs.total += length;
  }
  return runs;
}

// Utterances of 20 random segments each, generated from `truth` at 60 fps plus Gaussian noise of
// `sigma`: the first `train_count` for training, the next `heldout_count` held out.
struct SyntheticUtterances {
  std::vector<train::UtterancePlan> plans;
  std::vector<train::FitData> train, heldout;
  core::CohenMassaroParameters truth;
};

inline SyntheticUtterances MakeSyntheticUtterances(std::mt19937_64& rng, const core::CohenMassaroParameters& truth,
                                                   int train_count, int heldout_count, double sigma) {
  SyntheticUtterances s;
  s.truth = truth;
  std::normal_distribution<double> noise(0.0, sigma);
  const int total = train_count + heldout_count;
  s.plans.reserve(static_cast<std::size_t>(total));
  for (int u = 0; u < total; ++u) {
    const auto segments = RandomSegments(rng, 20);
    s.plans.push_back(train::UtterancePlan::Make(segments, Rows(segments, 60.0), 60.0));
  }
  for (int u = 0; u < total; ++u) {
    const auto& plan = s.plans[static_cast<std::size_t>(u)];
    const Eigen::VectorXd z = core::EvaluateCohenMassaro(s.truth, plan.segments, plan.times_s);
    train::FitData d{&plan, {}};
    for (Eigen::Index k = 0; k < z.size(); ++k) d.values.push_back(z[k] + noise(rng));
    (u < train_count ? s.train : s.heldout).push_back(std::move(d));
  }
  return s;
}

// The same from a truth drawn by TruthParameters.
inline SyntheticUtterances MakeSyntheticUtterances(std::mt19937_64& rng, int train_count, int heldout_count, double sigma) {
  const core::CohenMassaroParameters truth = TruthParameters(rng);
  return MakeSyntheticUtterances(rng, truth, train_count, heldout_count, sigma);
}

}  // namespace facecap::test

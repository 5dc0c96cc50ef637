#pragma once
// The float kernels of values-only Cohen-Massaro evaluation (synthesis) in AVX2 + FMA: eight
// lanes and fused multiply-adds where the portable Eigen build has four SSE lanes. Compiled for
// that target function by function and chosen at run time, so the binary still runs on CPUs
// without AVX2 (the portable path in coarticulation_values.cpp then runs instead).
#include <cstddef>
#include <cstdint>

namespace facecap::train::avx2 {

// True when this CPU has AVX2 and FMA (and the build targets x86-64); cheap to call.
bool Available();

// One segment's run of times: out[j] = log_a − rate·d_j^α with d_j = |t_j − τ|, rate θ for times
// before τ and φ from it on; max_log[j] = max(max_log[j], out[j]).
struct LogDominanceRun {
  const double* times;  // the run's times (s)
  std::int64_t count;
  double tau;
  float log_a, theta, phi, alpha;
};
void LogDominance(const LogDominanceRun& run, float* out, float* max_log);

// One tile of times, both passes fused: per term its log-dominance over its lanes [lo, hi) of the
// tile (as LogDominance computes it) and the running maximum per lane; then w = e^{l − max} and
// numerator += w·target, denominator += w, terms in the order given. `times` holds `lanes` times
// (a multiple of 8, padded past the last real one); max_log, numerator and denominator `lanes`
// floats each, overwritten; scratch at least Σ over terms of their 8-lane blocks × 8 floats
// (TileScratch). The log-dominances never leave the tile's scratch, which stays in cache.
struct TileTerm {
  double tau;
  float log_a, theta, phi, alpha, target;
  std::int32_t lo, hi;  // lanes of the tile the term covers, lo < hi
};
// Floats of scratch a term takes: its lanes rounded out to whole 8-lane blocks.
inline std::int64_t TileScratch(const TileTerm& term) { return ((term.hi + 7) & ~7) - (term.lo & ~7); }
void EvaluateTile(const double* times, std::int32_t lanes, const TileTerm* terms, std::size_t count, float* scratch,
                  float* max_log, float* numerator, float* denominator);

// Eight segments at once, one per lane: out[j] = log_a[j] − rate_j·d_j^α[j] with d_j = |times[j] −
// tau[j]| and rate θ before τ, φ from it on; d^α always as e^{α ln d} (pruning bounds, where one
// ulp does not matter). Each pointer holds eight values.
struct LaneSegments {
  const double* tau;
  const float *log_a, *theta, *phi, *alpha;
};
void LogDominanceLanes(const double* times, const LaneSegments& segments, float* out);
// Synthesis's territory floors (training/synthesis_reach.h), eight territories per call: for
// territory j with plan-time edges [low[j], high[j]], floors[j] is the largest over the segments
// at segments + o (o = 0 … offsets − 1, lane j) of their lowest log-dominance over the territory —
// at its far edge from τ, and also at the near edge where τ lies inside it — each as
// LogDominanceLanes evaluates it, so the floors are the same bits.
void TerritoryFloors(const double* low, const double* high, const LaneSegments& segments, int offsets, float* floors);

// Synthesis's pruning bounds (training/synthesis_reach.h). One segment against eight territories:
// bit j of the result is set when its log-dominance at the point of territory j nearest to τ,
// clamp(τ, starts[j], ends[j]), is at least thresholds[j] (d^α always as e^{α ln d}).
struct ReachSegment {
  double tau;
  float log_a, theta, phi, alpha;
};
unsigned ReachMask(const double* starts, const double* ends, const float* thresholds, const ReachSegment& segment);
// ReachMask for two windows of eight territories at once (a segment's first window either way):
// the same bits, in about the time of one.
struct ReachWindow {
  const double *starts, *ends;
  const float* thresholds;
};
void ReachMasks(const ReachWindow& forward, const ReachWindow& backward, const ReachSegment& segment,
                unsigned* forward_kept, unsigned* backward_kept);
// Eight classes' reach against one threshold: out[j] = ((log_a[j] − threshold) / rate[j])^(1/α[j])
// from log_rate = ln rate and inv_alpha = 1/α, 0 where log_a[j] ≤ threshold (the class never
// reaches it). Relative error ~1e−6; the caller widens it.
void ReachDistances(const float* log_a, const float* log_rate, const float* inv_alpha, float threshold, float* out);

// Synthesis's FAPs from its scores (training/synthesis.cpp): out = scores · components + mean for
// `rows` rows, with fused multiply-adds in the order k = 0 … inner − 1 (so within an ulp or two of
// Eigen's product, not the same bits). Column-major: scores rows × inner (column stride
// score_stride), components inner × outputs (column stride inner), out rows × outputs (column
// stride out_stride).
struct ProductRows {
  const double* scores;
  std::int64_t score_stride;
  const double* components;
  const double* mean;
  int inner, outputs;
  std::int64_t rows;
  double* out;
  std::int64_t out_stride;
};
void MultiplyRows(const ProductRows& product);

// The vector exp and log of the kernels, one value at a time (for tests against std::exp/log).
float Exp(float x);
float Log(float x);

}  // namespace facecap::train::avx2

#pragma once
// The float kernels of values-only Cohen-Massaro evaluation (synthesis) in AVX2 + FMA: eight
// lanes and fused multiply-adds where the portable Eigen build has four SSE lanes. Compiled for
// that target function by function and chosen at run time, so the binary still runs on CPUs
// without AVX2 (the portable path in coarticulation_values.cpp then runs instead).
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

// w_j = e^{l_j − max_log_j}; numerator_j += w_j·target, denominator_j += w_j.
void Accumulate(const float* log_dominance, const float* max_log, std::int64_t count, float target, float* numerator,
                float* denominator);

// The vector exp and log of the kernels, one value at a time (for tests against std::exp/log).
float Exp(float x);
float Log(float x);

}  // namespace facecap::train::avx2

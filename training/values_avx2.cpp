#include "training/values_avx2.h"

#include <algorithm>
#include <cmath>
#include <limits>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define FACECAP_AVX2 __attribute__((target("avx2,fma")))
#endif

namespace facecap::train::avx2 {

#ifdef FACECAP_AVX2
namespace {

// e^x with the Cephes single-precision polynomial (relative error ~2e−7 over the clamped range):
// x = n·ln 2 + r with |r| ≤ ln 2 / 2, e^r by a degree-6 polynomial, 2^n through the exponent bits.
// Inputs below −87.3 give ~1e−38 rather than 0, which no weight of a normalised sum notices.
FACECAP_AVX2 inline __m256 ExpPs(__m256 x) {
  x = _mm256_max_ps(x, _mm256_set1_ps(-87.3365f));  // NaN lanes become the lower clamp
  x = _mm256_min_ps(x, _mm256_set1_ps(88.3762f));
  const __m256 n = _mm256_round_ps(_mm256_mul_ps(x, _mm256_set1_ps(1.44269504088896341f)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  // ln 2 in two parts so that n·ln 2 is exact to float precision.
  x = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693359375f), x);
  x = _mm256_fnmadd_ps(n, _mm256_set1_ps(-2.12194440e-4f), x);
  __m256 y = _mm256_set1_ps(1.9875691500e-4f);
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(1.3981999507e-3f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(8.3334519073e-3f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(4.1665795894e-2f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(1.6666665459e-1f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(5.0000001201e-1f));
  y = _mm256_fmadd_ps(y, _mm256_mul_ps(x, x), _mm256_add_ps(x, _mm256_set1_ps(1.0f)));
  const __m256i exponent = _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
  return _mm256_mul_ps(y, _mm256_castsi256_ps(exponent));
}

// ln x for normal x > 0 (Cephes): x = m·2^e with m in [√½, √2), ln m by a degree-9 polynomial in
// m − 1. Callers mask x ≤ 0 themselves.
FACECAP_AVX2 inline __m256 LogPs(__m256 x) {
  x = _mm256_max_ps(x, _mm256_castsi256_ps(_mm256_set1_epi32(0x00800000)));  // smallest normal
  __m256 e = _mm256_cvtepi32_ps(
      _mm256_sub_epi32(_mm256_srli_epi32(_mm256_castps_si256(x), 23), _mm256_set1_epi32(126)));
  // The mantissa as a float in [0.5, 1).
  x = _mm256_or_ps(_mm256_and_ps(x, _mm256_castsi256_ps(_mm256_set1_epi32(~0x7f800000))), _mm256_set1_ps(0.5f));
  const __m256 small = _mm256_cmp_ps(x, _mm256_set1_ps(0.707106781186547524f), _CMP_LT_OQ);
  e = _mm256_sub_ps(e, _mm256_and_ps(_mm256_set1_ps(1.0f), small));
  x = _mm256_add_ps(_mm256_sub_ps(x, _mm256_set1_ps(1.0f)), _mm256_and_ps(x, small));  // m − 1 or 2m − 1
  const __m256 z = _mm256_mul_ps(x, x);
  __m256 y = _mm256_set1_ps(7.0376836292e-2f);
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(-1.1514610310e-1f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(1.1676998740e-1f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(-1.2420140846e-1f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(1.4249322787e-1f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(-1.6668057665e-1f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(2.0000714765e-1f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(-2.4999993993e-1f));
  y = _mm256_fmadd_ps(y, x, _mm256_set1_ps(3.3333331174e-1f));
  y = _mm256_mul_ps(_mm256_mul_ps(y, x), z);
  y = _mm256_fmadd_ps(e, _mm256_set1_ps(-2.12194440e-4f), y);
  y = _mm256_fnmadd_ps(z, _mm256_set1_ps(0.5f), y);
  return _mm256_fmadd_ps(e, _mm256_set1_ps(0.693359375f), _mm256_add_ps(x, y));
}

enum class Shape { kLinear, kSquare, kRoot, kGeneral };

// Eight log-dominances at times[0..8) (the segment's τ, log A, θ, φ and α).
template <Shape kShape>
FACECAP_AVX2 inline __m256 LogDominance8(const double* times, double tau_s, float log_a, float theta, float phi,
                                         float alpha) {
  const __m256d tau = _mm256_set1_pd(tau_s);
  // t − τ in double (long utterances: t is up to hours, d is what must stay precise), then float.
  const __m128 low = _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_loadu_pd(times), tau));
  const __m128 high = _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_loadu_pd(times + 4), tau));
  const __m256 offset = _mm256_set_m128(high, low);
  const __m256 d = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), offset);
  const __m256 before = _mm256_cmp_ps(offset, _mm256_setzero_ps(), _CMP_LT_OQ);
  const __m256 rate = _mm256_blendv_ps(_mm256_set1_ps(phi), _mm256_set1_ps(theta), before);
  __m256 shape;
  if constexpr (kShape == Shape::kLinear) {
    shape = d;
  } else if constexpr (kShape == Shape::kSquare) {
    shape = _mm256_mul_ps(d, d);
  } else if constexpr (kShape == Shape::kRoot) {
    shape = _mm256_sqrt_ps(d);
  } else {  // d^α = e^{α ln d}, and 0 at d = 0
    const __m256 positive = _mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_GT_OQ);
    shape = _mm256_and_ps(ExpPs(_mm256_mul_ps(_mm256_set1_ps(alpha), LogPs(d))), positive);
  }
  return _mm256_fnmadd_ps(rate, shape, _mm256_set1_ps(log_a));
}

// Eight times of a run: log-dominance in `out`, the running maximum in `max_log`.
template <Shape kShape>
FACECAP_AVX2 inline void StoreLogDominance8(const double* times, const LogDominanceRun& run, float* out, float* max_log) {
  const __m256 l = LogDominance8<kShape>(times, run.tau, run.log_a, run.theta, run.phi, run.alpha);
  _mm256_storeu_ps(out, l);
  _mm256_storeu_ps(max_log, _mm256_max_ps(_mm256_loadu_ps(max_log), l));
}

template <Shape kShape>
FACECAP_AVX2 void LogDominanceRunOf(const LogDominanceRun& run, float* out, float* max_log) {
  std::int64_t j = 0;
  for (; j + 8 <= run.count; j += 8) StoreLogDominance8<kShape>(run.times + j, run, out + j, max_log + j);
  if (j == run.count) return;
  // The last few times through padded copies (τ itself: d = 0, harmless and not stored).
  double times[8];
  float l[8], m[8];
  const auto rest = run.count - j;
  std::fill_n(times, 8, run.tau);
  std::fill_n(m, 8, 0.0f);
  std::copy_n(run.times + j, rest, times);
  std::copy_n(max_log + j, rest, m);
  StoreLogDominance8<kShape>(times, run, l, m);
  std::copy_n(l, rest, out + j);
  std::copy_n(m, rest, max_log + j);
}

// The lanes of the block starting at lane `block` that lie in [lo, hi), as a mask.
FACECAP_AVX2 inline __m256 LanesInside(std::int32_t block, std::int32_t lo, std::int32_t hi) {
  const __m256i lane = _mm256_add_epi32(_mm256_set1_epi32(block), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  const __m256i inside = _mm256_andnot_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(lo), lane),
                                             _mm256_cmpgt_epi32(_mm256_set1_epi32(hi), lane));
  return _mm256_castsi256_ps(inside);
}

std::int32_t FirstBlock(const TileTerm& term) { return term.lo & ~7; }
std::int32_t EndBlock(const TileTerm& term) { return (term.hi + 7) & ~7; }

// Pass 1 for one term: its log-dominances into `out` (lanes outside [lo, hi) of its edge blocks
// −∞, which no maximum notices) and the lanes' running maximum.
template <Shape kShape>
FACECAP_AVX2 void TermLogDominance(const double* times, const TileTerm& term, float* out, float* max_log) {
  const __m256 minus_infinity = _mm256_set1_ps(-std::numeric_limits<float>::infinity());
  for (std::int32_t j = FirstBlock(term), end = EndBlock(term); j < end; j += 8, out += 8) {
    __m256 l = LogDominance8<kShape>(times + j, term.tau, term.log_a, term.theta, term.phi, term.alpha);
    if (j < term.lo || j + 8 > term.hi) l = _mm256_blendv_ps(minus_infinity, l, LanesInside(j, term.lo, term.hi));
    _mm256_storeu_ps(out, l);
    _mm256_storeu_ps(max_log + j, _mm256_max_ps(_mm256_loadu_ps(max_log + j), l));
  }
}

// Eight segments' log-dominances, one per lane, at times (t0: lanes 0–3, t1: lanes 4–7); d^α as
// e^{α ln d} (pruning bounds).
FACECAP_AVX2 inline __m256 LaneLogDominance(__m256d t0, __m256d t1, const LaneSegments& segments) {
  const __m128 low = _mm256_cvtpd_ps(_mm256_sub_pd(t0, _mm256_loadu_pd(segments.tau)));
  const __m128 high = _mm256_cvtpd_ps(_mm256_sub_pd(t1, _mm256_loadu_pd(segments.tau + 4)));
  const __m256 offset = _mm256_set_m128(high, low);
  const __m256 d = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), offset);
  const __m256 before = _mm256_cmp_ps(offset, _mm256_setzero_ps(), _CMP_LT_OQ);
  const __m256 rate = _mm256_blendv_ps(_mm256_loadu_ps(segments.phi), _mm256_loadu_ps(segments.theta), before);
  const __m256 positive = _mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_GT_OQ);
  const __m256 shape = _mm256_and_ps(ExpPs(_mm256_mul_ps(_mm256_loadu_ps(segments.alpha), LogPs(d))), positive);
  return _mm256_fnmadd_ps(rate, shape, _mm256_loadu_ps(segments.log_a));
}

// Four territories' nearest points to τ, clamp(τ, start, end), as offsets from τ: in double
// (hours into a take), then float.
FACECAP_AVX2 inline __m128 NearestOffset4(const double* starts, const double* ends, __m256d tau) {
  const __m256d point = _mm256_min_pd(_mm256_max_pd(tau, _mm256_loadu_pd(starts)), _mm256_loadu_pd(ends));
  return _mm256_cvtpd_ps(_mm256_sub_pd(point, tau));
}

// ReachMask's body, inlined where two windows are tested at once.
FACECAP_AVX2 inline unsigned ReachBits(const double* starts, const double* ends, const float* thresholds,
                                       const ReachSegment& segment) {
  const __m256d tau = _mm256_set1_pd(segment.tau);
  const __m256 offset = _mm256_set_m128(NearestOffset4(starts + 4, ends + 4, tau), NearestOffset4(starts, ends, tau));
  const __m256 d = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), offset);
  const __m256 before = _mm256_cmp_ps(offset, _mm256_setzero_ps(), _CMP_LT_OQ);
  const __m256 rate = _mm256_blendv_ps(_mm256_set1_ps(segment.phi), _mm256_set1_ps(segment.theta), before);
  const __m256 positive = _mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_GT_OQ);
  const __m256 shape = _mm256_and_ps(ExpPs(_mm256_mul_ps(_mm256_set1_ps(segment.alpha), LogPs(d))), positive);
  const __m256 l = _mm256_fnmadd_ps(rate, shape, _mm256_set1_ps(segment.log_a));
  return static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(l, _mm256_loadu_ps(thresholds), _CMP_GE_OQ)));
}

}  // namespace

FACECAP_AVX2 void LogDominance(const LogDominanceRun& run, float* out, float* max_log) {
  if (run.alpha == 1.0f) return LogDominanceRunOf<Shape::kLinear>(run, out, max_log);
  if (run.alpha == 2.0f) return LogDominanceRunOf<Shape::kSquare>(run, out, max_log);
  if (run.alpha == 0.5f) return LogDominanceRunOf<Shape::kRoot>(run, out, max_log);
  LogDominanceRunOf<Shape::kGeneral>(run, out, max_log);
}

FACECAP_AVX2 void EvaluateTile(const double* times, std::int32_t lanes, const TileTerm* terms, std::size_t count,
                               float* scratch, float* max_log, float* numerator, float* denominator) {
  std::fill_n(max_log, lanes, -std::numeric_limits<float>::infinity());
  std::fill_n(numerator, lanes, 0.0f);
  std::fill_n(denominator, lanes, 0.0f);
  float* out = scratch;
  for (std::size_t i = 0; i < count; ++i) {
    const TileTerm& term = terms[i];
    if (term.alpha == 1.0f) TermLogDominance<Shape::kLinear>(times, term, out, max_log);
    else if (term.alpha == 2.0f) TermLogDominance<Shape::kSquare>(times, term, out, max_log);
    else if (term.alpha == 0.5f) TermLogDominance<Shape::kRoot>(times, term, out, max_log);
    else TermLogDominance<Shape::kGeneral>(times, term, out, max_log);
    out += TileScratch(term);
  }
  // Pass 2 over the same scratch, still in cache. The −∞ lanes get weight exactly 0 (the vector
  // exp clamps, so they are masked), so each lane sums exactly its own terms.
  const __m256 minus_infinity = _mm256_set1_ps(-std::numeric_limits<float>::infinity());
  const float* l = scratch;
  for (std::size_t i = 0; i < count; ++i) {
    const TileTerm& term = terms[i];
    const __m256 target = _mm256_set1_ps(term.target);
    for (std::int32_t j = FirstBlock(term), end = EndBlock(term); j < end; j += 8, l += 8) {
      const __m256 log_dominance = _mm256_loadu_ps(l);
      __m256 w = ExpPs(_mm256_sub_ps(log_dominance, _mm256_loadu_ps(max_log + j)));
      w = _mm256_and_ps(w, _mm256_cmp_ps(log_dominance, minus_infinity, _CMP_NEQ_OQ));
      _mm256_storeu_ps(numerator + j, _mm256_fmadd_ps(w, target, _mm256_loadu_ps(numerator + j)));
      _mm256_storeu_ps(denominator + j, _mm256_add_ps(w, _mm256_loadu_ps(denominator + j)));
    }
  }
}

FACECAP_AVX2 void LogDominanceLanes(const double* times, const LaneSegments& segments, float* out) {
  _mm256_storeu_ps(out, LaneLogDominance(_mm256_loadu_pd(times), _mm256_loadu_pd(times + 4), segments));
}

FACECAP_AVX2 void TerritoryFloors(const double* low, const double* high, const LaneSegments& segments, int offsets,
                                  float* floors) {
  const __m256d low0 = _mm256_loadu_pd(low), low1 = _mm256_loadu_pd(low + 4);
  const __m256d high0 = _mm256_loadu_pd(high), high1 = _mm256_loadu_pd(high + 4);
  __m256 floor = _mm256_set1_ps(-std::numeric_limits<float>::infinity());
  for (int o = 0; o < offsets; ++o) {
    const LaneSegments at{segments.tau + o, segments.log_a + o, segments.theta + o, segments.phi + o, segments.alpha + o};
    const __m256d tau0 = _mm256_loadu_pd(at.tau), tau1 = _mm256_loadu_pd(at.tau + 4);
    // A log-dominance falls away from τ on both sides, so over a territory that τ is not inside
    // its lowest is at the far edge: one evaluation instead of two unless some lane holds its τ.
    const __m256d far0 = _mm256_blendv_pd(high0, low0, _mm256_cmp_pd(tau0, high0, _CMP_GE_OQ));
    const __m256d far1 = _mm256_blendv_pd(high1, low1, _mm256_cmp_pd(tau1, high1, _CMP_GE_OQ));
    __m256 lowest = LaneLogDominance(far0, far1, at);
    const __m256d inside0 = _mm256_and_pd(_mm256_cmp_pd(tau0, low0, _CMP_GT_OQ), _mm256_cmp_pd(tau0, high0, _CMP_LT_OQ));
    const __m256d inside1 = _mm256_and_pd(_mm256_cmp_pd(tau1, low1, _CMP_GT_OQ), _mm256_cmp_pd(tau1, high1, _CMP_LT_OQ));
    if (_mm256_movemask_pd(_mm256_or_pd(inside0, inside1))) {
      const __m256d near0 = _mm256_blendv_pd(low0, high0, _mm256_cmp_pd(tau0, low0, _CMP_LE_OQ));
      const __m256d near1 = _mm256_blendv_pd(low1, high1, _mm256_cmp_pd(tau1, low1, _CMP_LE_OQ));
      lowest = _mm256_min_ps(lowest, LaneLogDominance(near0, near1, at));
    }
    floor = _mm256_max_ps(floor, lowest);
  }
  _mm256_storeu_ps(floors, floor);
}

FACECAP_AVX2 unsigned ReachMask(const double* starts, const double* ends, const float* thresholds,
                                const ReachSegment& segment) {
  return ReachBits(starts, ends, thresholds, segment);
}

FACECAP_AVX2 void ReachMasks(const ReachWindow& forward, const ReachWindow& backward, const ReachSegment& segment,
                             unsigned* forward_kept, unsigned* backward_kept) {
  // Two independent chains in one body: each alone is a dependent log, exp and compare, so the
  // core waits on its latency; interleaved, the second fills the first one's gaps.
  *forward_kept = ReachBits(forward.starts, forward.ends, forward.thresholds, segment);
  *backward_kept = ReachBits(backward.starts, backward.ends, backward.thresholds, segment);
}

FACECAP_AVX2 void ReachDistances(const float* log_a, const float* log_rate, const float* inv_alpha, float threshold,
                                 float* out) {
  const __m256 excess = _mm256_sub_ps(_mm256_loadu_ps(log_a), _mm256_set1_ps(threshold));
  const __m256 reaches = _mm256_cmp_ps(excess, _mm256_setzero_ps(), _CMP_GT_OQ);
  const __m256 log_distance = _mm256_mul_ps(_mm256_sub_ps(LogPs(excess), _mm256_loadu_ps(log_rate)), _mm256_loadu_ps(inv_alpha));
  _mm256_storeu_ps(out, _mm256_and_ps(ExpPs(log_distance), reaches));
}

namespace {

// Outputs j … j + kGroup − 1 of rows [r, r + 8): kGroup × 2 accumulators, so the FMA chains (K
// deep) run side by side instead of waiting on each other.
template <int kGroup>
FACECAP_AVX2 inline void ProductBlock(const ProductRows& p, std::int64_t r, int j) {
  __m256d low[kGroup], high[kGroup];
  for (int g = 0; g < kGroup; ++g) low[g] = high[g] = _mm256_set1_pd(p.mean[j + g]);
  for (int k = 0; k < p.inner; ++k) {
    const double* column = p.scores + k * p.score_stride + r;
    const __m256d s0 = _mm256_loadu_pd(column), s1 = _mm256_loadu_pd(column + 4);
    for (int g = 0; g < kGroup; ++g) {
      const __m256d c = _mm256_broadcast_sd(p.components + (j + g) * p.inner + k);
      low[g] = _mm256_fmadd_pd(s0, c, low[g]);
      high[g] = _mm256_fmadd_pd(s1, c, high[g]);
    }
  }
  for (int g = 0; g < kGroup; ++g) {
    double* out = p.out + (j + g) * p.out_stride + r;
    _mm256_storeu_pd(out, low[g]);
    _mm256_storeu_pd(out + 4, high[g]);
  }
}

}  // namespace

FACECAP_AVX2 void MultiplyRows(const ProductRows& p) {
  constexpr std::int64_t kChunk = 256;  // rows whose scores stay in L1 while every output is written
  const std::int64_t whole = p.rows / 8 * 8;
  for (std::int64_t chunk = 0; chunk < whole; chunk += kChunk) {
    const std::int64_t chunk_end = std::min(whole, chunk + kChunk);
    int j = 0;
    for (; j + 4 <= p.outputs; j += 4)
      for (std::int64_t r = chunk; r < chunk_end; r += 8) ProductBlock<4>(p, r, j);
    for (; j < p.outputs; ++j)
      for (std::int64_t r = chunk; r < chunk_end; r += 8) ProductBlock<1>(p, r, j);
  }
  for (std::int64_t r = whole; r < p.rows; ++r)  // the last few rows, the same fused sums
    for (int j = 0; j < p.outputs; ++j) {
      double sum = p.mean[j];
      for (int k = 0; k < p.inner; ++k) sum = std::fma(p.scores[k * p.score_stride + r], p.components[j * p.inner + k], sum);
      p.out[j * p.out_stride + r] = sum;
    }
}

FACECAP_AVX2 float Exp(float x) { return _mm256_cvtss_f32(ExpPs(_mm256_set1_ps(x))); }
FACECAP_AVX2 float Log(float x) { return _mm256_cvtss_f32(LogPs(_mm256_set1_ps(x))); }

bool Available() {
  static const bool available = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");  // asked once
  return available;
}

#else  // not x86-64 with GCC/Clang: never available, never called

bool Available() { return false; }
void LogDominance(const LogDominanceRun&, float*, float*) {}
void EvaluateTile(const double*, std::int32_t, const TileTerm*, std::size_t, float*, float*, float*, float*) {}
void LogDominanceLanes(const double*, const LaneSegments&, float*) {}
void TerritoryFloors(const double*, const double*, const LaneSegments&, int, float*) {}
unsigned ReachMask(const double*, const double*, const float*, const ReachSegment&) { return 0; }
void ReachMasks(const ReachWindow&, const ReachWindow&, const ReachSegment&, unsigned*, unsigned*) {}
void ReachDistances(const float*, const float*, const float*, float, float*) {}
void MultiplyRows(const ProductRows&) {}
float Exp(float) { return 0; }
float Log(float) { return 0; }

#endif

}  // namespace facecap::train::avx2

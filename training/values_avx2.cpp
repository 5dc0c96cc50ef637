#include "training/values_avx2.h"

#include <algorithm>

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

// Eight times: log-dominance in `out`, the running maximum in `max_log`.
template <Shape kShape>
FACECAP_AVX2 inline void LogDominance8(const double* times, const LogDominanceRun& run, float* out, float* max_log) {
  const __m256d tau = _mm256_set1_pd(run.tau);
  // t − τ in double (long utterances: t is up to hours, d is what must stay precise), then float.
  const __m128 low = _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_loadu_pd(times), tau));
  const __m128 high = _mm256_cvtpd_ps(_mm256_sub_pd(_mm256_loadu_pd(times + 4), tau));
  const __m256 offset = _mm256_set_m128(high, low);
  const __m256 d = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), offset);
  const __m256 before = _mm256_cmp_ps(offset, _mm256_setzero_ps(), _CMP_LT_OQ);
  const __m256 rate = _mm256_blendv_ps(_mm256_set1_ps(run.phi), _mm256_set1_ps(run.theta), before);
  __m256 shape;
  if constexpr (kShape == Shape::kLinear) {
    shape = d;
  } else if constexpr (kShape == Shape::kSquare) {
    shape = _mm256_mul_ps(d, d);
  } else if constexpr (kShape == Shape::kRoot) {
    shape = _mm256_sqrt_ps(d);
  } else {  // d^α = e^{α ln d}, and 0 at d = 0
    const __m256 positive = _mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_GT_OQ);
    shape = _mm256_and_ps(ExpPs(_mm256_mul_ps(_mm256_set1_ps(run.alpha), LogPs(d))), positive);
  }
  const __m256 l = _mm256_fnmadd_ps(rate, shape, _mm256_set1_ps(run.log_a));
  _mm256_storeu_ps(out, l);
  _mm256_storeu_ps(max_log, _mm256_max_ps(_mm256_loadu_ps(max_log), l));
}

template <Shape kShape>
FACECAP_AVX2 void LogDominanceRunOf(const LogDominanceRun& run, float* out, float* max_log) {
  std::int64_t j = 0;
  for (; j + 8 <= run.count; j += 8) LogDominance8<kShape>(run.times + j, run, out + j, max_log + j);
  if (j == run.count) return;
  // The last few times through padded copies (τ itself: d = 0, harmless and not stored).
  double times[8];
  float l[8], m[8];
  const auto rest = run.count - j;
  std::fill_n(times, 8, run.tau);
  std::fill_n(m, 8, 0.0f);
  std::copy_n(run.times + j, rest, times);
  std::copy_n(max_log + j, rest, m);
  LogDominance8<kShape>(times, run, l, m);
  std::copy_n(l, rest, out + j);
  std::copy_n(m, rest, max_log + j);
}

FACECAP_AVX2 inline void Accumulate8(const float* l, const float* max_log, __m256 target, float* numerator,
                                     float* denominator) {
  const __m256 w = ExpPs(_mm256_sub_ps(_mm256_loadu_ps(l), _mm256_loadu_ps(max_log)));
  _mm256_storeu_ps(numerator, _mm256_fmadd_ps(w, target, _mm256_loadu_ps(numerator)));
  _mm256_storeu_ps(denominator, _mm256_add_ps(w, _mm256_loadu_ps(denominator)));
}

}  // namespace

FACECAP_AVX2 void LogDominance(const LogDominanceRun& run, float* out, float* max_log) {
  if (run.alpha == 1.0f) return LogDominanceRunOf<Shape::kLinear>(run, out, max_log);
  if (run.alpha == 2.0f) return LogDominanceRunOf<Shape::kSquare>(run, out, max_log);
  if (run.alpha == 0.5f) return LogDominanceRunOf<Shape::kRoot>(run, out, max_log);
  LogDominanceRunOf<Shape::kGeneral>(run, out, max_log);
}

FACECAP_AVX2 void Accumulate(const float* log_dominance, const float* max_log, std::int64_t count, float target,
                             float* numerator, float* denominator) {
  const __m256 t = _mm256_set1_ps(target);
  std::int64_t j = 0;
  for (; j + 8 <= count; j += 8) Accumulate8(log_dominance + j, max_log + j, t, numerator + j, denominator + j);
  if (j == count) return;
  float l[8] = {}, m[8] = {}, num[8] = {}, den[8] = {};
  const auto rest = count - j;
  std::copy_n(log_dominance + j, rest, l);
  std::copy_n(max_log + j, rest, m);
  std::copy_n(numerator + j, rest, num);
  std::copy_n(denominator + j, rest, den);
  Accumulate8(l, m, t, num, den);
  std::copy_n(num, rest, numerator + j);
  std::copy_n(den, rest, denominator + j);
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
void Accumulate(const float*, const float*, std::int64_t, float, float*, float*) {}
float Exp(float) { return 0; }
float Log(float) { return 0; }

#endif

}  // namespace facecap::train::avx2

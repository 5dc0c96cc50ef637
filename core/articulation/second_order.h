#pragma once
// Critically damped second-order target dynamics: an articulator x driven toward a target u(t)
//
//   x'' = ω² (u − x) − 2ω x',   ω = 1 / time_constant_s
//
// sampled at rate_hz with u held constant over each sample interval (zero-order hold). Each step
// uses the exact solution of the ODE over the interval, not an Euler step, so the result does not
// depend on the sample rate beyond the hold itself and is stable for any time constant.
// With e = x − u and h = 1 / rate_hz, a = ω h, E = exp(−a):
//
//   e(h) = (e0 (1 + a) + v0 h) E
//   v(h) = (v0 (1 − a) − e0 ω a) E
//
// Sample k of the output is x at t = k / rate_hz, and targets[k] is u on [k, k + 1) / rate_hz, so
// x[0] = x0 (at rest) and targets[k] first shows in x[k + 1]. A unit step from rest gives
// x(t) = 1 − (1 + t/τ) e^(−t/τ) at every sample, with no overshoot. As the time constant goes to
// 0 the response becomes x[k + 1] = targets[k] (one sample of hold delay).
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace facecap::core {

// Throws OptionsError naming the argument unless rate_hz and time_constant_s are finite and > 0
// and x0 is finite; Error naming the sample for a non-finite target. Returns targets.size()
// samples (empty for empty targets).
std::vector<double> CriticallyDampedResponse(std::span<const double> targets, double rate_hz,
                                             double time_constant_s, double x0);

// The same recursion on any scalar type (for fitting the time constant with Ceres Jets; exp and
// comparison by ADL). No checks: callers validate once outside the fit. out must have room for
// count values.
template <typename T>
void CriticallyDampedResponseT(const T* targets, std::size_t count, double rate_hz, const T& time_constant_s,
                               const T& x0, T* out) {
  using std::exp;
  const double h = 1.0 / rate_hz;
  const T omega = T(1.0) / time_constant_s;
  const T a = omega * h;
  // Beyond a ≈ 700, E underflows: the step is fully settled. Setting the state directly avoids
  // inf · 0 in ω a E for tiny time constants.
  const bool settled = a > T(700.0);
  const T decay = settled ? T(0.0) : T(exp(-a));
  T x = x0;
  T v(0.0);
  for (std::size_t k = 0; k < count; ++k) {
    out[k] = x;
    const T& u = targets[k];
    if (settled) {
      x = u;
      v = T(0.0);
      continue;
    }
    const T e = x - u;
    const T e_next = (e * (T(1.0) + a) + v * h) * decay;
    const T v_next = (v * (T(1.0) - a) - e * omega * a) * decay;
    x = u + e_next;
    v = v_next;
  }
}

}  // namespace facecap::core

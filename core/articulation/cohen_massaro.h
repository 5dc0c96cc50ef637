#pragma once
// Cohen–Massaro coarticulation (Beskow & Nordenberg, eqs. 3–4; Cohen & Massaro 1993): each
// speech segment pulls one articulatory parameter toward its viseme's target with a dominance
// that peaks at the segment's centre and decays on either side; the trajectory is the
// dominance-weighted mean of the targets.
//
//   τ_i   = (start_i + end_i) / 2                                   (s)
//   D_i(t) = A_v · exp(−θ_v · (τ_i − t)^α_v)   for t <  τ_i          (anticipation)
//   D_i(t) = A_v · exp(−φ_v · (t − τ_i)^α_v)   for t >= τ_i          (carry-over)
//   z(t)  = Σ_i T_{v_i} D_i(t) / Σ_i D_i(t)                          v = v_i, the viseme class
//
// Units: times in seconds, θ and φ in s^−α, A dimensionless, T in the parameter's unit (FAPU or
// PCA score). Silence is one more viseme class with its own target and dominance.
//
// Numerics: D_i underflows to 0 for every segment when t is far from all of them (θ·d^α > ~745),
// which would make z = 0/0. The evaluator therefore works with log-dominances
// l_i = log A_v − rate·d^α and normalises by their maximum m: z = Σ T e^{l_i − m} / Σ e^{l_i − m};
// the largest term is exactly 1, so z is defined for every finite t (far from all segments it
// tends to the target of the segment with the slowest decay there). d^α is evaluated as
// exp(α·log d) for d > 0 and as 0 at d = 0, so the derivative with respect to α stays finite at
// the centres (pow(0, α) has a log(0) in its α-derivative).
//
// The evaluator is a template on the scalar type so Ceres Jets (and any type with exp, log,
// +, −, ·, /, < and construction from double found by ADL) can flow through it unchanged.
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace facecap::core {

// One viseme class's dominance function.
template <typename T>
struct DominanceParametersT {
  T magnitude;  // A > 0: relative strength against neighbouring segments
  T theta;      // θ > 0 (s^−α): anticipatory decay rate, before the centre
  T phi;        // φ > 0 (s^−α): carry-over decay rate, after the centre
  T alpha;      // α in [0.5, 4]: shape of the decay (1 = exponential in time, 2 = Gaussian)
};
using DominanceParameters = DominanceParametersT<double>;

// Bounds on α. Below 0.5 the dominance has a near-vertical cusp at the centre (unbounded slope
// in t, which makes fits chase single samples). Above 2 it becomes a flat-topped super-Gaussian;
// fits want that for about a third of the classes (at the old bound of 2, 636 of 1 890 fitted
// class shapes of the paper-scale corpus sat on it), and allowing up to 4 lowered the held-out
// error of every emotion (mean −4.5 % with patience 8) while only 8 % stay on the new bound;
// allowing 8 was no better (docs/model.md, bench_training). The same bounds go to Ceres as
// parameter limits.
inline constexpr double kMinDominanceAlpha = 0.5;
inline constexpr double kMaxDominanceAlpha = 4.0;
// "[0.5, 4]", for messages.
std::string DominanceAlphaRange();
// Upper bound on the decay rates θ and φ (s^−α), for training and model files alike. Unbounded, a
// fit drives the rate of a class that should not be there towards infinity (7.5·10¹⁴ was seen at
// paper scale) and writes a model no reader can trust; at 10¹² the dominance has fallen by e^−77
// one frame (1/60 s) from its centre even at α = 4, so the bound changes no synthesis, and the
// float kernels cannot overflow with it (10¹² · 3 600^4 < 10³⁸).
inline constexpr double kMaxDominanceRate = 1e12;
// Bounds on the magnitude A, 1/kMaxDominanceMagnitude … kMaxDominanceMagnitude: only ratios of
// magnitudes matter, and unbounded a quasi-Newton fit took a class that should win wherever it
// reaches to A = 2·10¹³ (dominance_reach_test); a model file holds the same range.
inline constexpr double kMaxDominanceMagnitude = 1e12;

struct CohenMassaroParameters {
  std::vector<double> target;                   // per viseme class
  std::vector<DominanceParameters> dominance;   // per viseme class, same size as target
  int class_count() const { return static_cast<int>(target.size()); }
  // Throws OptionsError naming the field: sizes equal and > 0, targets finite, magnitude > 0,
  // theta > 0, phi > 0 (all finite), alpha in [kMinDominanceAlpha, kMaxDominanceAlpha].
  void Check() const;
};

// A speech segment (phone or viseme interval). τ = (start_s + end_s) / 2.
struct Segment {
  double start_s = 0.0;
  double end_s = 0.0;
  int viseme = 0;  // viseme class, index into CohenMassaroParameters
  double centre_s() const { return 0.5 * (start_s + end_s); }
};

// Throws Error unless `segments` is non-empty, every start/end is finite with start <= end, and
// every viseme is in [0, class_count). Names the segment.
void CheckSegments(std::span<const Segment> segments, int class_count);

// z(t) for one time. `target_of(v)` returns T_v, `dominance_of(v)` a DominanceParametersT<T>
// (by value or reference); both are called with viseme classes of `segments` only. Preconditions
// (not checked here, to keep the inner loop of a fit lean): segments non-empty, magnitudes > 0,
// t finite — run CheckSegments / Check once outside the loop.
template <typename T, typename TargetOf, typename DominanceOf>
T CohenMassaroValue(std::span<const Segment> segments, double t, TargetOf&& target_of,
                    DominanceOf&& dominance_of) {
  using std::exp;
  using std::log;
  // Pass 1: log-dominances and their maximum. A small stack buffer would do for typical
  // sentences, but segment counts are unbounded, so keep it simple: recompute in pass 2.
  auto log_dominance = [&](const Segment& segment) -> T {
    const auto& d = dominance_of(segment.viseme);
    const double tau = segment.centre_s();
    const double distance = t < tau ? tau - t : t - tau;
    const T& rate = t < tau ? d.theta : d.phi;
    const T shape = distance > 0.0 ? T(exp(d.alpha * std::log(distance))) : T(0.0);
    return T(log(d.magnitude) - rate * shape);
  };
  T max_log = log_dominance(segments[0]);
  for (std::size_t i = 1; i < segments.size(); ++i) {
    T value = log_dominance(segments[i]);
    if (max_log < value) max_log = value;
  }
  T numerator(0.0);
  T denominator(0.0);
  for (const Segment& segment : segments) {
    const T weight = exp(log_dominance(segment) - max_log);
    numerator = numerator + weight * target_of(segment.viseme);
    denominator = denominator + weight;
  }
  return numerator / denominator;  // denominator >= 1: the maximal term is exp(0)
}

// Convenience over spans indexed by viseme class (e.g. views of Ceres parameter blocks).
template <typename T>
T CohenMassaroValue(std::span<const Segment> segments, double t, std::span<const T> targets,
                    std::span<const DominanceParametersT<T>> dominance) {
  return CohenMassaroValue<T>(
      segments, t, [&](int v) -> const T& { return targets[static_cast<std::size_t>(v)]; },
      [&](int v) -> const DominanceParametersT<T>& { return dominance[static_cast<std::size_t>(v)]; });
}

// z at each time (seconds). Checks parameters and segments first (throws OptionsError / Error);
// throws Error for a non-finite time.
Eigen::VectorXd EvaluateCohenMassaro(const CohenMassaroParameters& parameters, std::span<const Segment> segments,
                                     std::span<const double> times);

// The normalised dominances, times × class_count: W(k, v) = Σ_{i: v_i = v} D_i(t_k) / Σ_i D_i(t_k).
// Rows sum to 1, z = W · target, and W(k, v) = ∂z(t_k)/∂T_v — the targets enter linearly, so
// with fixed dominance they are a linear least-squares problem. Only `dominance` of `parameters`
// is used (class_count = dominance.size(); `target` may be empty); its entries and the segments
// are checked as in EvaluateCohenMassaro.
Eigen::MatrixXd CohenMassaroWeights(const CohenMassaroParameters& parameters, std::span<const Segment> segments,
                                    std::span<const double> times);

}  // namespace facecap::core

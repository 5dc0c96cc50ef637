// Values-only Cohen-Massaro evaluation, segment by segment (training's held-out error, evaluation
// and synthesis): each segment's log-dominance over the contiguous run of times it can reach is
// one vectorised expression (no gathers), then the runs are normalised per time. The same terms
// as the frame-by-frame path of EvaluatePlan.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "training/coarticulation_cost.h"
#include "training/values_avx2.h"

namespace facecap::train {
namespace {

// Real = float (synthesis: twice the SIMD lanes) keeps times as offsets from the segment centre
// computed in double, so long utterances lose nothing to the float's range; the weights then
// carry a relative error of about 1e−6.
template <typename Real>
void EvaluatePortably(const UtterancePlan& plan, const double* const* blocks, const ValueRuns& runs, double* values) {
  using Array = Eigen::Array<Real, Eigen::Dynamic, 1>;
  const auto times = static_cast<Eigen::Index>(plan.rows.size());
  const Eigen::Map<const Eigen::ArrayXd> t(plan.times_s.data(), times);
  Array log_dominance(runs.total);
  Array max_log = Array::Constant(times, -std::numeric_limits<Real>::infinity());
  Eigen::Index at = 0;
  for (std::size_t i = 0; i < runs.length.size(); ++i) {
    const auto n = runs.length[i];
    const auto first = runs.first[i];
    if (n == 0) continue;
    const double* p = blocks[plan.segment_block[i]];
    const double tau = plan.segments[i].centre_s();
    // The run splits at τ: before it the anticipatory rate θ applies, from it on the carry-over φ.
    const auto split = static_cast<Eigen::Index>(
        std::lower_bound(plan.times_s.begin() + first, plan.times_s.begin() + first + n, tau) -
        (plan.times_s.begin() + first));
    auto out = log_dominance.segment(at, n);
    // d = |t − τ| in double, then Real: long utterances lose nothing to a float's range.
    out.head(split) = (tau - t.segment(first, split)).template cast<Real>();
    out.tail(n - split) = (t.segment(first + split, n - split) - tau).template cast<Real>();
    // d^α; the solver's bounds leave many classes at α = 0.5 or 2, and 1 is the start value.
    const auto alpha = static_cast<Real>(p[4]);
    if (p[4] == 2.0) out = out.square();
    else if (p[4] == 0.5) out = out.sqrt();
    else if (p[4] != 1.0) out = (alpha * out.log()).exp();  // d = 0: exp(−∞) clamps to ~0 (select() is not vectorised)
    out.head(split) = static_cast<Real>(p[1]) - static_cast<Real>(std::exp(p[2])) * out.head(split);
    out.tail(n - split) = static_cast<Real>(p[1]) - static_cast<Real>(std::exp(p[3])) * out.tail(n - split);
    max_log.segment(first, n) = max_log.segment(first, n).max(out);
    at += n;
  }
  Array numerator = Array::Zero(times), denominator = Array::Zero(times);
  at = 0;
  for (std::size_t i = 0; i < runs.length.size(); ++i) {
    const auto n = runs.length[i];
    if (n == 0) continue;
    const auto first = runs.first[i];
    const Array w = (log_dominance.segment(at, n) - max_log.segment(first, n)).exp();
    numerator.segment(first, n) += w * static_cast<Real>(blocks[plan.segment_block[i]][0]);
    denominator.segment(first, n) += w;
    at += n;
  }
  Eigen::Map<Eigen::ArrayXd>(values, times) = (numerator / denominator).template cast<double>();
}

// The same passes through the AVX2 kernels (values_avx2.h), in float.
void EvaluateAvx2(const UtterancePlan& plan, const double* const* blocks, const ValueRuns& runs, double* values) {
  const auto times = static_cast<std::size_t>(plan.rows.size());
  // Every element is written before it is read: no zero-fill (the runs of an hour's synthesis
  // hold tens of millions of values per component).
  const std::unique_ptr<float[]> log_dominance(new float[static_cast<std::size_t>(runs.total)]);
  std::vector<float> max_log(times, -std::numeric_limits<float>::infinity());
  std::size_t at = 0;
  for (std::size_t i = 0; i < runs.length.size(); ++i) {
    const auto n = runs.length[i];
    if (n == 0) continue;
    const auto first = static_cast<std::size_t>(runs.first[i]);
    const double* p = blocks[plan.segment_block[i]];
    const avx2::LogDominanceRun run{plan.times_s.data() + first, n, plan.segments[i].centre_s(),
                                    static_cast<float>(p[1]), static_cast<float>(std::exp(p[2])),
                                    static_cast<float>(std::exp(p[3])), static_cast<float>(p[4])};
    avx2::LogDominance(run, log_dominance.get() + at, max_log.data() + first);
    at += static_cast<std::size_t>(n);
  }
  std::vector<float> numerator(times, 0.0f), denominator(times, 0.0f);
  at = 0;
  for (std::size_t i = 0; i < runs.length.size(); ++i) {
    const auto n = runs.length[i];
    if (n == 0) continue;
    const auto first = static_cast<std::size_t>(runs.first[i]);
    avx2::Accumulate(log_dominance.get() + at, max_log.data() + first, n,
                     static_cast<float>(blocks[plan.segment_block[i]][0]), numerator.data() + first,
                     denominator.data() + first);
    at += static_cast<std::size_t>(n);
  }
  for (std::size_t k = 0; k < times; ++k) values[k] = static_cast<double>(numerator[k] / denominator[k]);
}

}  // namespace

void EvaluateRuns(const UtterancePlan& plan, const double* const* blocks, const ValueRuns& runs, double* values,
                  ValuesKernel kernel) {
  if (!plan.single_precision) return EvaluatePortably<double>(plan, blocks, runs, values);
  if (kernel == ValuesKernel::kAuto && avx2::Available()) return EvaluateAvx2(plan, blocks, runs, values);
  EvaluatePortably<float>(plan, blocks, runs, values);
}

}  // namespace facecap::train

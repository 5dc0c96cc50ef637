#include "training/coarticulation_cost.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace facecap::train {

UtterancePlan UtterancePlan::Make(std::vector<core::Segment> segments, std::vector<std::int64_t> rows, double fps) {
  UtterancePlan plan;
  plan.segments = std::move(segments);
  plan.rows = std::move(rows);
  for (const auto& s : plan.segments) plan.classes.push_back(s.viseme);
  std::sort(plan.classes.begin(), plan.classes.end());
  plan.classes.erase(std::unique(plan.classes.begin(), plan.classes.end()), plan.classes.end());
  for (const auto& s : plan.segments)
    plan.segment_block.push_back(static_cast<int>(
        std::lower_bound(plan.classes.begin(), plan.classes.end(), s.viseme) - plan.classes.begin()));
  plan.times_s.resize(plan.rows.size());
  for (std::size_t k = 0; k < plan.rows.size(); ++k) plan.times_s[k] = static_cast<double>(plan.rows[k]) / fps;
  plan.ordered = true;
  for (std::size_t i = 1; i < plan.segments.size(); ++i)
    plan.ordered = plan.ordered && plan.segments[i].start_s >= plan.segments[i - 1].start_s &&
                   plan.segments[i].end_s >= plan.segments[i - 1].end_s;
  for (const auto& s : plan.segments) {
    const double half = 0.5 * (s.end_s - s.start_s);
    plan.log_half_width.push_back(half > 0 ? std::log(half) : -std::numeric_limits<double>::infinity());
  }
  plan.time_segment.assign(plan.rows.size(), -1);
  if (plan.ordered) {
    std::size_t c = 0;
    for (std::size_t k = 0; k < plan.times_s.size(); ++k) {
      const double t = plan.times_s[k];
      while (c < plan.segments.size() && plan.segments[c].end_s <= t) ++c;
      if (c < plan.segments.size() && plan.segments[c].start_s <= t) plan.time_segment[k] = static_cast<int>(c);
    }
    // The last segment's end belongs to it (tiers end exactly at the last frame's time or later).
    for (std::size_t k = 0; k < plan.times_s.size(); ++k)
      if (plan.time_segment[k] < 0 && !plan.segments.empty() && plan.times_s[k] == plan.segments.back().end_s)
        plan.time_segment[k] = static_cast<int>(plan.segments.size() - 1);
  }
  return plan;
}

namespace {

double Power(double log_base, double exponent) {  // base^exponent from log base; 0 for base 0
  return std::isinf(log_base) ? 0.0 : std::exp(exponent * log_base);
}

// For each segment c, the segments whose dominance can matter for times inside c. For times in
// c the largest log-dominance m(t) is at least c's own at its farther edge, floor_c. Segment i is
// kept for c when its log-dominance at the point of c nearest to τ_i is within
// kNegligibleLogWeight of floor_c; the scan outward stops once i is below the lowest floor of all.
std::vector<std::vector<int>> Reach(const UtterancePlan& plan, const double* const* blocks) {
  const std::size_t n = plan.segments.size();
  std::vector<double> floor(n);
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < n; ++c) {
    const double* p = blocks[plan.segment_block[c]];
    const double rate = std::exp(std::max(p[2], p[3]));
    floor[c] = p[1] - rate * Power(plan.log_half_width[c], p[4]);
    lowest = std::min(lowest, floor[c]);
  }
  std::vector<std::vector<int>> reach(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = blocks[plan.segment_block[i]];
    const double tau = plan.segments[i].centre_s();
    std::size_t lo = i, hi = i;
    for (std::size_t c = i + 1; c < n; ++c) {
      const double d = std::max(0.0, plan.segments[c].start_s - tau);
      const double l = p[1] - std::exp(p[3]) * (d > 0 ? std::exp(p[4] * std::log(d)) : 0.0);
      if (l >= floor[c] - kNegligibleLogWeight) hi = c;
      if (l < lowest - kNegligibleLogWeight) break;
    }
    for (std::size_t c = i; c-- > 0;) {
      const double d = std::max(0.0, tau - plan.segments[c].end_s);
      const double l = p[1] - std::exp(p[2]) * (d > 0 ? std::exp(p[4] * std::log(d)) : 0.0);
      if (l >= floor[c] - kNegligibleLogWeight) lo = c;
      if (l < lowest - kNegligibleLogWeight) break;
    }
    for (std::size_t c = lo; c <= hi; ++c) reach[c].push_back(static_cast<int>(i));
  }
  return reach;
}

}  // namespace

void EvaluatePlan(const UtterancePlan& plan, const double* const* blocks, double* values, double* const* jacobians) {
  const auto times = static_cast<Eigen::Index>(plan.rows.size());
  const auto count = static_cast<Eigen::Index>(plan.segments.size());
  const std::size_t block_count = plan.classes.size();
  if (jacobians)
    for (std::size_t b = 0; b < block_count; ++b)
      if (jacobians[b]) std::fill_n(jacobians[b], times * kClassBlockSize, 0.0);
  const std::vector<std::vector<int>> reach = plan.ordered ? Reach(plan, blocks) : std::vector<std::vector<int>>{};
  std::vector<double> theta(block_count), phi(block_count);  // the rates, once per evaluation
  for (std::size_t b = 0; b < block_count; ++b) {
    theta[b] = std::exp(blocks[b][2]);
    phi[b] = std::exp(blocks[b][3]);
  }
  std::vector<int> all(static_cast<std::size_t>(count));
  for (Eigen::Index i = 0; i < count; ++i) all[static_cast<std::size_t>(i)] = static_cast<int>(i);
  // Per-candidate scratch, reused across frames. The transcendental functions run on whole
  // arrays (Eigen vectorises log and exp), which is most of the cost of a fit.
  using Array = Eigen::ArrayXd;
  Array distance(count), alpha(count), rate(count), log_a(count), target(count), log_d(count), shape(count), l(count),
      w(count);
  std::vector<std::uint8_t> before(static_cast<std::size_t>(count));
  for (Eigen::Index k = 0; k < times; ++k) {
    const int containing = plan.time_segment[static_cast<std::size_t>(k)];
    const std::vector<int>& candidates = containing >= 0 ? reach[static_cast<std::size_t>(containing)] : all;
    const auto n = static_cast<Eigen::Index>(candidates.size());
    const double t = plan.times_s[static_cast<std::size_t>(k)];
    for (Eigen::Index j = 0; j < n; ++j) {
      const int i = candidates[static_cast<std::size_t>(j)];
      const auto b = static_cast<std::size_t>(plan.segment_block[static_cast<std::size_t>(i)]);
      const double tau = plan.segments[static_cast<std::size_t>(i)].centre_s();
      const bool is_before = t < tau;
      before[static_cast<std::size_t>(j)] = is_before ? 1 : 0;
      distance[j] = is_before ? tau - t : t - tau;
      rate[j] = is_before ? theta[b] : phi[b];
      alpha[j] = blocks[b][4];
      log_a[j] = blocks[b][1];
      target[j] = blocks[b][0];
    }
    // d^α = e^{α log d}; at d = 0 log d = −∞ and d^α = 0 (and ∂/∂α = 0 below).
    log_d.head(n) = distance.head(n).log();
    shape.head(n) = (distance.head(n) > 0).select((alpha.head(n) * log_d.head(n)).exp(), 0.0);
    l.head(n) = log_a.head(n) - rate.head(n) * shape.head(n);
    w.head(n) = (l.head(n) - l.head(n).maxCoeff()).exp();
    const double denominator = w.head(n).sum();
    const double z = (w.head(n) * target.head(n)).sum() / denominator;
    values[k] = z;
    if (!jacobians) continue;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (w[j] < 1e-300) continue;  // underflowed: no influence on value or derivatives
      const int b = plan.segment_block[static_cast<std::size_t>(candidates[static_cast<std::size_t>(j)])];
      double* row = jacobians[b] ? jacobians[b] + k * kClassBlockSize : nullptr;
      if (!row) continue;
      const double g = w[j] / denominator;
      const double dl = g * (target[j] - z);
      const double rs = rate[j] * shape[j];
      row[0] += g;
      row[1] += dl;
      row[before[static_cast<std::size_t>(j)] ? 2 : 3] -= dl * rs;
      if (distance[j] > 0) row[4] -= dl * rs * log_d[j];
    }
  }
}

CohenMassaroUtteranceCost::CohenMassaroUtteranceCost(const UtterancePlan* plan, const double* values)
    : plan_(plan), values_(values) {
  set_num_residuals(static_cast<int>(plan->rows.size()));
  for (std::size_t b = 0; b < plan->classes.size(); ++b) mutable_parameter_block_sizes()->push_back(kClassBlockSize);
}

bool CohenMassaroUtteranceCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  EvaluatePlan(*plan_, parameters, residuals, jacobians);
  const std::size_t n = plan_->rows.size();
  for (std::size_t k = 0; k < n; ++k) {
    residuals[k] -= values_[k];
    if (!std::isfinite(residuals[k])) return false;  // tells Ceres to shrink the step
  }
  return true;
}

void ToBlock(double target, const core::DominanceParameters& dominance, double* block) {
  block[0] = target;
  block[1] = std::log(dominance.magnitude);
  block[2] = std::log(dominance.theta);
  block[3] = std::log(dominance.phi);
  block[4] = dominance.alpha;
}

core::DominanceParameters DominanceOf(const double* block) {
  return {std::exp(block[1]), std::exp(block[2]), std::exp(block[3]), block[4]};
}

}  // namespace facecap::train

#include "training/coarticulation_cost.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/error.h"
#include "training/values_avx2.h"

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
  plan.time_segment.assign(plan.rows.size(), -1);
  if (plan.ordered && !plan.segments.empty()) {
    // Territories tile the time line: segment c owns [start_c, start_{c+1}), the first also
    // everything before it and the last everything after, so gaps (dropped unseen classes) and
    // frames past the tier's end belong to a neighbour.
    const std::size_t n = plan.segments.size();
    const double inf = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < n; ++c) {
      plan.territory_start.push_back(c == 0 ? -inf : plan.segments[c].start_s);
      plan.territory_end.push_back(c + 1 == n ? inf : plan.segments[c + 1].start_s);
    }
    std::size_t c = 0;
    for (std::size_t k = 0; k < plan.times_s.size(); ++k) {
      while (c + 1 < n && plan.territory_end[c] <= plan.times_s[k]) ++c;
      plan.time_segment[k] = static_cast<int>(c);
    }
    plan.covered = true;
    plan.segment_first_time.assign(plan.segments.size(), 0);
    plan.segment_end_time.assign(plan.segments.size(), 0);
    // time_segment is non-decreasing, so each segment's times are one run; empty runs start where
    // the next non-empty one does.
    std::int64_t k = static_cast<std::int64_t>(plan.time_segment.size());
    for (std::size_t s = plan.segments.size(); s-- > 0;) {
      std::int64_t end = k;
      while (k > 0 && plan.time_segment[static_cast<std::size_t>(k - 1)] >= static_cast<int>(s)) --k;
      plan.segment_first_time[s] = k;
      plan.segment_end_time[s] = end;
    }
  }
  return plan;
}

namespace {

// d^α with exact shortcuts for the exponents the solver's start and bounds make common; in
// float arithmetic for plans evaluated in single precision (the bounds only steer pruning).
double Shape(double d, double alpha, bool single) {
  if (!(d > 0)) return 0.0;
  if (alpha == 1.0) return d;
  if (alpha == 2.0) return d * d;
  if (alpha == 0.5) return std::sqrt(d);
  if (single) return std::exp(static_cast<float>(alpha) * std::log(static_cast<float>(d)));
  return std::exp(alpha * std::log(d));
}

// Per segment: log A, θ, φ, α and τ, looked up once per evaluation.
struct SegmentTerms {
  double log_a, theta, phi, alpha, tau;
  bool single;
  double ShapeAt(double d) const { return Shape(d, alpha, single); }
  double LogDominanceAt(double t) const { return log_a - (t < tau ? theta : phi) * ShapeAt(std::abs(t - tau)); }
};

std::vector<SegmentTerms> Terms(const UtterancePlan& plan, const double* const* blocks) {
  std::vector<SegmentTerms> terms;
  terms.reserve(plan.segments.size());
  for (std::size_t i = 0; i < plan.segments.size(); ++i) {
    const double* p = blocks[plan.segment_block[i]];
    terms.push_back({p[1], std::exp(p[2]), std::exp(p[3]), p[4], plan.segments[i].centre_s(), plan.single_precision});
  }
  return terms;
}

// The segments' parameters in float lanes, eight segments a vector (padded with the last
// segment), for the AVX2 pruning bounds: the floors and the first territories of a scan are
// evaluated for eight segments per vector instead of one kernel call per segment.
class SegmentLanes {
 public:
  explicit SegmentLanes(const std::vector<SegmentTerms>& terms) : count_(terms.size()) {
    const std::size_t padded = (count_ + 7) / 8 * 8;
    tau_.resize(padded);
    log_a_.resize(padded);
    theta_.resize(padded);
    phi_.resize(padded);
    alpha_.resize(padded);
    for (std::size_t j = 0; j < padded; ++j) {
      const SegmentTerms& t = terms[std::min(j, count_ - 1)];
      tau_[j] = t.tau;
      log_a_[j] = static_cast<float>(t.log_a);
      theta_[j] = static_cast<float>(t.theta);
      phi_[j] = static_cast<float>(t.phi);
      alpha_[j] = static_cast<float>(t.alpha);
    }
    times_.resize(padded);
  }
  std::size_t padded() const { return tau_.size(); }
  // out[j − first] for j in [first, first + 8): segment j's log-dominance at time_of(j); a NaN
  // time (no such territory) is evaluated at the centre instead, and not used.
  template <typename TimeOf>
  void Evaluate(std::size_t first, const TimeOf& time_of, float* out) {
    for (std::size_t j = first; j < first + 8; ++j) {
      const double t = j < count_ ? time_of(j) : tau_[j];
      times_[j] = std::isnan(t) ? tau_[j] : t;
    }
    avx2::LogDominanceLanes(&times_[first], {&tau_[first], &log_a_[first], &theta_[first], &phi_[first], &alpha_[first]},
                            out);
  }

 private:
  std::size_t count_;
  std::vector<double> tau_, times_;
  std::vector<float> log_a_, theta_, phi_, alpha_;
};

// For each segment i, the range of territories [lo, hi] where its dominance can matter. For t in
// territory c the largest log-dominance m(t) is at least the minimum over the territory of c's
// own and of each of its three neighbours either way (a log-dominance is unimodal in t, so its
// minimum over an interval is at an end); the largest of these minima is floor_c. Segment i is
// kept for c when its log-dominance at the point of c nearest to τᵢ is within
// plan.negligible_log_weight of floor_c; the scan outward stops once i is below every floor
// further out.
std::vector<std::pair<std::size_t, std::size_t>> ReachRanges(const UtterancePlan& plan, const double* const* blocks) {
  const std::size_t n = plan.segments.size();
  if (n == 0) return {};
  const std::vector<SegmentTerms> terms = Terms(plan, blocks);
  // On AVX2 CPUs the bounds are evaluated in float vectors: eight segments at a time for the
  // floors and the first eight territories each way, eight territories at a time for one
  // segment's longer reach. Double plans (training) too: the bounds only choose which terms are
  // summed, and a float's 1e−7 relative error in a log-dominance is nothing against the cut-off
  // of 25 (the scalar double bounds with libm's exp and log were an eighth of a fit's time).
  const bool vector = avx2::Available();
  constexpr std::size_t kChunk = 8;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::optional<SegmentLanes> lanes;
  if (vector) lanes.emplace(terms);
  // Territory c's part of the plan's times: [edges[2c], edges[2c + 1]]. Over an unbounded
  // territory (before the first or after the last segment) no floor holds.
  const double front = plan.times_s.empty() ? 0.0 : plan.times_s.front();
  const double back = plan.times_s.empty() ? 0.0 : plan.times_s.back();
  std::vector<double> edges(2 * n);
  for (std::size_t c = 0; c < n; ++c) {
    edges[2 * c] = std::max(plan.territory_start[c], front);
    edges[2 * c + 1] = std::min(plan.territory_end[c], back);
  }
  // Segment j's log-dominance at the ends of territories j − K … j + K (edge m of 2(2K + 1) is
  // edges[2(j − K) + m]); its lowest over a territory is at one of them (unimodal), and any
  // segment's lowest bounds m(t) there from below. The immediate neighbours alone were not
  // enough: where a class's dominance falls off a cliff on one side (a fitted θ of 1e8 s^−α) and
  // its neighbours decay fast too, the floor dropped to −500 and every segment of an hour then
  // scanned, and was kept, hundreds of territories out (1 050 terms per frame in one component
  // of a paper-scale model, against 11 that matter). Segments a few phones away, broad ones
  // especially, hold the floor up.
  constexpr std::size_t kFloorNeighbours = 3;  // K
  constexpr std::size_t kFloorEdges = 2 * (2 * kFloorNeighbours + 1);
  const auto edge_of = [&](std::size_t j, std::size_t m) {
    const std::size_t e = 2 * j + m;  // 2(j − K) + m + 2K, unsigned
    return e >= 2 * kFloorNeighbours && e - 2 * kFloorNeighbours < 2 * n ? edges[e - 2 * kFloorNeighbours] : nan;
  };
  std::vector<double> floor(n, -std::numeric_limits<double>::infinity());
  for (std::size_t first = 0; first < n; first += kChunk) {
    float at_edge[kFloorEdges][kChunk];
    if (vector)
      for (std::size_t m = 0; m < kFloorEdges; ++m)
        lanes->Evaluate(first, [&](std::size_t j) { return edge_of(j, m); }, at_edge[m]);
    for (std::size_t j = first; j < std::min(n, first + kChunk); ++j) {
      const std::size_t lane = j - first;
      for (std::size_t c = j > kFloorNeighbours ? j - kFloorNeighbours : 0; c < std::min(n, j + kFloorNeighbours + 1); ++c) {
        const std::size_t m = 2 * (c + kFloorNeighbours - j);
        const double lowest = vector ? std::min(at_edge[m][lane], at_edge[m + 1][lane])
                                     : std::min(terms[j].LogDominanceAt(edges[2 * c]), terms[j].LogDominanceAt(edges[2 * c + 1]));
        floor[c] = std::max(floor[c], lowest);
      }
    }
  }
  // The lowest floor from c onward in each direction: once segment i is below it, no territory
  // further out can keep it.
  std::vector<double> lowest_after(n), lowest_before(n);
  for (std::size_t c = n; c-- > 0;) lowest_after[c] = std::min(floor[c], c + 1 < n ? lowest_after[c + 1] : floor[c]);
  for (std::size_t c = 0; c < n; ++c) lowest_before[c] = std::min(floor[c], c > 0 ? lowest_before[c - 1] : floor[c]);
  std::vector<std::pair<std::size_t, std::size_t>> ranges(n);
  const double cut = plan.negligible_log_weight;
  float chunk[kChunk], scratch[kChunk];
  // Segment i at the times [times, times + count): the next chunk of a long scan.
  const auto chunk_at = [&](const SegmentTerms& term, const double* times, std::size_t count) {
    std::fill_n(scratch, kChunk, 0.0f);
    const avx2::LogDominanceRun run{times, static_cast<std::int64_t>(count), term.tau, static_cast<float>(term.log_a),
                                    static_cast<float>(term.theta), static_cast<float>(term.phi),
                                    static_cast<float>(term.alpha)};
    avx2::LogDominance(run, chunk, scratch);
  };
  for (std::size_t first = 0; first < n; first += kChunk) {
    // The first kChunk territories after (starts) and before (ends) each of eight segments.
    float after[kChunk][kChunk], before[kChunk][kChunk];
    if (vector)
      for (std::size_t m = 0; m < kChunk; ++m) {
        float out[kChunk];
        lanes->Evaluate(first, [&](std::size_t j) { return j + 1 + m < n ? plan.territory_start[j + 1 + m] : nan; }, out);
        for (std::size_t lane = 0; lane < kChunk; ++lane) after[lane][m] = out[lane];
        lanes->Evaluate(first, [&](std::size_t j) { return j >= 1 + m ? plan.territory_end[j - 1 - m] : nan; }, out);
        for (std::size_t lane = 0; lane < kChunk; ++lane) before[lane][m] = out[lane];
      }
    for (std::size_t i = first; i < std::min(n, first + kChunk); ++i) {
      const SegmentTerms& term = terms[i];
      std::size_t lo = i, hi = i;
      // Forward over the starts of the territories after i (past τᵢ, so φ applies); a chunk
      // holds the starts of [c, c + 8).
      const float* values = after[i - first];
      for (std::size_t c = i + 1, in_chunk = 0; c < n; ++c, ++in_chunk) {
        double l;
        if (vector) {
          if (in_chunk == kChunk) {
            chunk_at(term, &plan.territory_start[c], std::min(kChunk, n - c));
            values = chunk;
            in_chunk = 0;
          }
          l = values[in_chunk];
        } else {
          l = term.log_a - term.phi * term.ShapeAt(plan.territory_start[c] - term.tau);
        }
        if (l >= floor[c] - cut) hi = c;
        if (l < lowest_after[c] - cut) break;
      }
      // Backward over the ends of the territories before i (before τᵢ, so θ applies); a later
      // chunk holds the ends of [low, c], ascending.
      values = before[i - first];
      bool first_chunk = true;
      std::size_t low = 0;
      for (std::size_t c = i, in_chunk = 0; c-- > 0; ++in_chunk) {
        double l;
        if (vector) {
          if (in_chunk == kChunk) {
            low = c + 1 >= kChunk ? c + 1 - kChunk : 0;
            chunk_at(term, &plan.territory_end[low], c + 1 - low);
            first_chunk = false;
            in_chunk = 0;
          }
          l = first_chunk ? values[in_chunk] : chunk[c - low];
        } else {
          l = term.log_a - term.theta * term.ShapeAt(term.tau - plan.territory_end[c]);
        }
        if (l >= floor[c] - cut) lo = c;
        if (l < lowest_before[c] - cut) break;
      }
      ranges[i] = {lo, hi};
    }
  }
  return ranges;
}

// Per segment c, the segments i whose range [lo_i, hi_i] includes c.
std::vector<std::vector<int>> Reach(const UtterancePlan& plan, const double* const* blocks) {
  std::vector<std::vector<int>> reach(plan.segments.size());
  const auto ranges = ReachRanges(plan, blocks);
  for (std::size_t i = 0; i < ranges.size(); ++i)
    for (std::size_t c = ranges[i].first; c <= ranges[i].second; ++c) reach[c].push_back(static_cast<int>(i));
  return reach;
}

}  // namespace

ValueRuns ReachedRuns(const UtterancePlan& plan, const double* const* blocks) {
  ValueRuns runs;
  if (!plan.covered) return runs;
  const auto ranges = ReachRanges(plan, blocks);
  runs.first.resize(ranges.size());
  runs.length.resize(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    runs.first[i] = plan.segment_first_time[ranges[i].first];
    runs.length[i] = plan.segment_end_time[ranges[i].second] - runs.first[i];
    runs.total += runs.length[i];
  }
  return runs;
}

namespace {

// EvaluatePlan's work; with `factors` the Jacobian rows are written without the factor (T_v − z)
// of the dominance columns (EvaluateJacobianFactors). Row k of block b is at jacobians[b] + k·stride;
// with stride kClassBlockSize each block's rows are zeroed here, otherwise the caller zeroed them.
void Evaluate(const UtterancePlan& plan, const double* const* blocks, double* values, double* const* jacobians,
              bool factors, std::int64_t stride = kClassBlockSize) {
  const auto times = static_cast<Eigen::Index>(plan.rows.size());
  const auto count = static_cast<Eigen::Index>(plan.segments.size());
  const std::size_t block_count = plan.classes.size();
  if (!jacobians && plan.covered) return EvaluateRuns(plan, blocks, ReachedRuns(plan, blocks), values);
  if (jacobians && stride == kClassBlockSize)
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
      double* row = jacobians[b] ? jacobians[b] + k * stride : nullptr;
      if (!row) continue;
      const double g = w[j] / denominator;
      const double dl = factors ? g : g * (target[j] - z);
      const double rs = rate[j] * shape[j];
      row[0] += g;
      row[1] += dl;
      row[before[static_cast<std::size_t>(j)] ? 2 : 3] -= dl * rs;
      if (distance[j] > 0) row[4] -= dl * rs * log_d[j];
    }
  }
}

}  // namespace

void EvaluatePlan(const UtterancePlan& plan, const double* const* blocks, double* values, double* const* jacobians) {
  Evaluate(plan, blocks, values, jacobians, false);
}

void EvaluateJacobianFactors(const UtterancePlan& plan, const double* const* blocks, double* values,
                             double* const* factors) {
  Evaluate(plan, blocks, values, factors, true);
}

void EvaluatePlanJacobianMatrix(const UtterancePlan& plan, const double* const* blocks, double* values, double* jacobian,
                                std::int64_t stride) {
  const std::size_t block_count = plan.classes.size();
  FACECAP_CHECK(stride >= kClassBlockSize * static_cast<std::int64_t>(block_count));
  std::fill_n(jacobian, static_cast<std::int64_t>(plan.rows.size()) * stride, 0.0);
  std::vector<double*> columns(block_count);
  for (std::size_t b = 0; b < block_count; ++b) columns[b] = jacobian + kClassBlockSize * static_cast<std::int64_t>(b);
  Evaluate(plan, blocks, values, columns.data(), false, stride);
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

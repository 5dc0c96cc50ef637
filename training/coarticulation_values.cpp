// Values-only Cohen-Massaro evaluation, segment by segment (training's held-out error, evaluation
// and synthesis): each segment's log-dominance over the contiguous run of times it can reach is
// one vectorised expression (no gathers), then the runs are normalised per time. The same terms
// as the frame-by-frame path of EvaluatePlan. Work goes tile by tile (kValueTileTimes times): both
// passes over a tile's terms run while its log-dominances are in cache.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "training/coarticulation_cost.h"
#include "training/values_avx2.h"

namespace facecap::train {
namespace {

// A tile's times [begin, end) of the plan, and the part [lo, hi) of it that segment i's run covers.
struct TileSpan {
  std::int64_t begin, end;
};
std::pair<std::int64_t, std::int64_t> Overlap(const ValueRuns& runs, int i, TileSpan tile) {
  const auto s = static_cast<std::size_t>(i);
  return {std::max(runs.first[s], tile.begin) - tile.begin,
          std::min(runs.first[s] + runs.length[s], tile.end) - tile.begin};
}

TileSpan SpanOf(const UtterancePlan& plan, std::size_t tile) {
  const auto times = static_cast<std::int64_t>(plan.times_s.size());
  const auto begin = static_cast<std::int64_t>(tile) * kValueTileTimes;
  return {begin, std::min(begin + kValueTileTimes, times)};
}

// Real = float (synthesis: twice the SIMD lanes) keeps times as offsets from the segment centre
// computed in double, so long utterances lose nothing to the float's range; the weights then
// carry a relative error of about 1e−6.
template <typename Real>
class PortableTiles {
 public:
  using Array = Eigen::Array<Real, Eigen::Dynamic, 1>;

  void Evaluate(const UtterancePlan& plan, const ValueRuns& runs, const ValueTiles& tiles, std::size_t tile,
                double* values) {
    const TileSpan span = SpanOf(plan, tile);
    const auto lanes = span.end - span.begin;
    const auto first = static_cast<std::size_t>(tiles.tile_start[tile]), last = static_cast<std::size_t>(tiles.tile_start[tile + 1]);
    if (log_dominance_.size() < tiles.tile_work[tile]) log_dominance_.resize(tiles.tile_work[tile]);
    max_log_.setConstant(lanes, -std::numeric_limits<Real>::infinity());
    const Eigen::Map<const Eigen::ArrayXd> t(plan.times_s.data() + span.begin, lanes);
    Eigen::Index at = 0;
    for (std::size_t e = first; e < last; ++e) {
      const auto [lo, hi] = Overlap(runs, tiles.segments[e], span);
      const auto n = hi - lo;
      const ValueTiles::Term& p = tiles.terms[static_cast<std::size_t>(tiles.segments[e])];
      // The run splits at τ: before it the anticipatory rate θ applies, from it on the carry-over φ.
      const auto split = static_cast<Eigen::Index>(
          std::lower_bound(plan.times_s.begin() + span.begin + lo, plan.times_s.begin() + span.begin + hi, p.tau) -
          (plan.times_s.begin() + span.begin + lo));
      auto out = log_dominance_.segment(at, n);
      // d = |t − τ| in double, then Real: long utterances lose nothing to a float's range.
      out.head(split) = (p.tau - t.segment(lo, split)).template cast<Real>();
      out.tail(n - split) = (t.segment(lo + split, n - split) - p.tau).template cast<Real>();
      // d^α; the solver's bounds leave many classes at α = 0.5 or 2, and 1 is the start value.
      const auto alpha = static_cast<Real>(p.alpha);
      if (p.alpha == 2.0) out = out.square();
      else if (p.alpha == 0.5) out = out.sqrt();
      else if (p.alpha != 1.0) out = (alpha * out.log()).exp();  // d = 0: exp(−∞) clamps to ~0 (select() is not vectorised)
      out.head(split) = static_cast<Real>(p.log_a) - static_cast<Real>(p.theta) * out.head(split);
      out.tail(n - split) = static_cast<Real>(p.log_a) - static_cast<Real>(p.phi) * out.tail(n - split);
      max_log_.segment(lo, n) = max_log_.segment(lo, n).max(out);
      at += n;
    }
    numerator_.setZero(lanes);
    denominator_.setZero(lanes);
    at = 0;
    for (std::size_t e = first; e < last; ++e) {
      const auto [lo, hi] = Overlap(runs, tiles.segments[e], span);
      const auto n = hi - lo;
      w_ = (log_dominance_.segment(at, n) - max_log_.segment(lo, n)).exp();
      numerator_.segment(lo, n) += w_ * static_cast<Real>(tiles.terms[static_cast<std::size_t>(tiles.segments[e])].target);
      denominator_.segment(lo, n) += w_;
      at += n;
    }
    Eigen::Map<Eigen::ArrayXd>(values + span.begin, lanes) = (numerator_ / denominator_).template cast<double>();
  }

 private:
  // Reused from tile to tile: no allocation per tile or segment once the largest tile is seen.
  Array log_dominance_, max_log_, numerator_, denominator_, w_;
};

// The same passes through the fused AVX2 tile kernel (values_avx2.h), in float.
class Avx2Tiles {
 public:
  void Evaluate(const UtterancePlan& plan, const ValueRuns& runs, const ValueTiles& tiles, std::size_t tile,
                double* values) {
    const TileSpan span = SpanOf(plan, tile);
    const auto count = static_cast<std::int32_t>(span.end - span.begin);
    const std::int32_t lanes = (count + 7) & ~7;
    const double* times = plan.times_s.data() + span.begin;
    if (lanes != count) {  // the last tile: its times padded with the last one (lanes never stored)
      std::copy_n(times, count, padded_times_);
      std::fill(padded_times_ + count, padded_times_ + lanes, times[count - 1]);
      times = padded_times_;
    }
    terms_.clear();
    std::int64_t scratch = 0;
    for (auto e = tiles.tile_start[tile]; e < tiles.tile_start[tile + 1]; ++e) {
      const int i = tiles.segments[static_cast<std::size_t>(e)];
      const auto [lo, hi] = Overlap(runs, i, span);
      const ValueTiles::Term& p = tiles.terms[static_cast<std::size_t>(i)];
      terms_.push_back({p.tau, static_cast<float>(p.log_a), static_cast<float>(p.theta), static_cast<float>(p.phi),
                        static_cast<float>(p.alpha), static_cast<float>(p.target), static_cast<std::int32_t>(lo),
                        static_cast<std::int32_t>(hi)});
      scratch += avx2::TileScratch(terms_.back());
    }
    if (static_cast<std::int64_t>(scratch_.size()) < scratch) scratch_.resize(static_cast<std::size_t>(scratch));
    avx2::EvaluateTile(times, lanes, terms_.data(), terms_.size(), scratch_.data(), max_log_, numerator_, denominator_);
    for (std::int32_t j = 0; j < count; ++j) values[span.begin + j] = static_cast<double>(numerator_[j] / denominator_[j]);
  }

 private:
  std::vector<avx2::TileTerm> terms_;
  std::vector<float> scratch_;
  alignas(32) double padded_times_[kValueTileTimes];
  alignas(32) float max_log_[kValueTileTimes], numerator_[kValueTileTimes], denominator_[kValueTileTimes];
};

template <typename Kernel>
void EvaluateTilesWith(const UtterancePlan& plan, const ValueRuns& runs, const ValueTiles& tiles, std::size_t first_tile,
                       std::size_t end_tile, double* values) {
  Kernel kernel;
  for (std::size_t tile = first_tile; tile < end_tile; ++tile) kernel.Evaluate(plan, runs, tiles, tile, values);
}

}  // namespace

ValueTiles TilesOf(const UtterancePlan& plan, const double* const* blocks, const ValueRuns& runs) {
  ValueTiles tiles;
  const auto times = static_cast<std::int64_t>(plan.times_s.size());
  const auto tile_count = static_cast<std::size_t>((times + kValueTileTimes - 1) / kValueTileTimes);
  // Each class's term once (its rates are exponentials), then copied per segment with its centre.
  std::vector<ValueTiles::Term> class_terms(plan.classes.size());
  for (std::size_t b = 0; b < class_terms.size(); ++b) {
    const double* p = blocks[b];
    class_terms[b] = {0.0, p[1], std::exp(p[2]), std::exp(p[3]), p[4], p[0]};
  }
  tiles.terms.resize(runs.first.size());
  for (std::size_t i = 0; i < runs.first.size(); ++i) {
    tiles.terms[i] = class_terms[static_cast<std::size_t>(plan.segment_block[i])];
    tiles.terms[i].tau = plan.segments[i].centre_s();
  }
  // Two passes (count, then fill in segment order): the lists live in one array.
  tiles.tile_start.assign(tile_count + 1, 0);
  tiles.tile_work.assign(tile_count, 0);
  const auto each_tile = [&](std::size_t i, const auto& visit) {
    if (runs.length[i] <= 0) return;
    const auto end = runs.first[i] + runs.length[i];
    for (auto tile = runs.first[i] / kValueTileTimes; tile * kValueTileTimes < end; ++tile)
      visit(static_cast<std::size_t>(tile), std::min(end, (tile + 1) * kValueTileTimes) -
                                                std::max(runs.first[i], tile * kValueTileTimes));
  };
  for (std::size_t i = 0; i < runs.first.size(); ++i)
    each_tile(i, [&](std::size_t tile, std::int64_t overlap) {
      ++tiles.tile_start[tile + 1];
      tiles.tile_work[tile] += overlap;
    });
  for (std::size_t tile = 0; tile < tile_count; ++tile) tiles.tile_start[tile + 1] += tiles.tile_start[tile];
  tiles.segments.resize(static_cast<std::size_t>(tiles.tile_start[tile_count]));
  std::vector<std::int64_t> next(tiles.tile_start.begin(), tiles.tile_start.end() - 1);
  for (std::size_t i = 0; i < runs.first.size(); ++i)
    each_tile(i, [&](std::size_t tile, std::int64_t) {
      tiles.segments[static_cast<std::size_t>(next[tile]++)] = static_cast<int>(i);
    });
  return tiles;
}

void EvaluateTiles(const UtterancePlan& plan, const ValueRuns& runs, const ValueTiles& tiles, std::size_t first_tile,
                   std::size_t end_tile, double* values, ValuesKernel kernel) {
  end_tile = std::min(end_tile, tiles.tile_count());
  if (!plan.single_precision) return EvaluateTilesWith<PortableTiles<double>>(plan, runs, tiles, first_tile, end_tile, values);
  if (kernel == ValuesKernel::kAuto && avx2::Available())
    return EvaluateTilesWith<Avx2Tiles>(plan, runs, tiles, first_tile, end_tile, values);
  EvaluateTilesWith<PortableTiles<float>>(plan, runs, tiles, first_tile, end_tile, values);
}

void EvaluateRuns(const UtterancePlan& plan, const double* const* blocks, const ValueRuns& runs, double* values,
                  ValuesKernel kernel) {
  const ValueTiles tiles = TilesOf(plan, blocks, runs);
  EvaluateTiles(plan, runs, tiles, 0, tiles.tile_count(), values, kernel);
}

}  // namespace facecap::train

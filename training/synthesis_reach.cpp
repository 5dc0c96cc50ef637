#include "training/synthesis_reach.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "training/values_avx2.h"

namespace facecap::train {
namespace {

constexpr std::size_t kLanes = 8;
constexpr std::size_t kFloorNeighbours = 3;  // as ReachRanges: three segments either way hold a floor up
constexpr float kInfinity = std::numeric_limits<float>::infinity();

std::size_t PaddedCount(std::size_t n) { return (n + kLanes - 1) / kLanes * kLanes; }

// The largest float not above x: a threshold rounded this way keeps every log-dominance the double
// comparison keeps (and at most a tie more).
float FloatBelow(double x) {
  const auto f = static_cast<float>(x);
  return static_cast<double>(f) > x ? std::nextafter(f, -kInfinity) : f;
}

// Per segment its parameters in float lanes, kFloorNeighbours slots of padding before and after
// (log A = −∞: a padding "neighbour" raises no floor), so that segment c + o of eight
// consecutive territories c is one contiguous load.
struct SegmentArrays {
  std::vector<double> tau;
  std::vector<float> log_a, theta, phi, alpha;
  void Fill(const UtterancePlan& plan, const double* const* blocks, std::size_t padded) {
    const std::size_t size = padded + 2 * kFloorNeighbours;
    tau.assign(size, 0.0);
    log_a.assign(size, -kInfinity);
    theta.assign(size, 1.0f);
    phi.assign(size, 1.0f);
    alpha.assign(size, 1.0f);
    // The rates once per class, not per segment (std::exp was a fifth of the bounds' time).
    std::vector<float> class_theta(plan.classes.size()), class_phi(plan.classes.size());
    for (std::size_t k = 0; k < plan.classes.size(); ++k) {
      class_theta[k] = static_cast<float>(std::exp(blocks[k][2]));
      class_phi[k] = static_cast<float>(std::exp(blocks[k][3]));
    }
    for (std::size_t i = 0; i < plan.segments.size(); ++i) {
      const auto k = static_cast<std::size_t>(plan.segment_block[i]);
      const std::size_t j = i + kFloorNeighbours;
      tau[j] = plan.segments[i].centre_s();
      log_a[j] = static_cast<float>(blocks[k][1]);
      theta[j] = class_theta[k];
      phi[j] = class_phi[k];
      alpha[j] = static_cast<float>(blocks[k][4]);
    }
  }
  avx2::LaneSegments At(std::size_t j) const { return {&tau[j], &log_a[j], &theta[j], &phi[j], &alpha[j]}; }
  avx2::ReachSegment Segment(std::size_t i) const {
    const std::size_t j = i + kFloorNeighbours;
    return {tau[j], log_a[j], theta[j], phi[j], alpha[j]};
  }
};

// Per block of eight territories and class, the closed-form bound of how far the class's
// dominance can reach into the block from outside: forward (carry-over φ, segments before the
// block) the earliest τ that any territory of the block or of a later block can keep, and
// backward (anticipatory θ) the latest.
class ClassReach {
 public:
  void Fill(const UtterancePlan& plan, const double* const* blocks, const std::vector<float>& block_threshold,
            const std::vector<double>& starts, const std::vector<double>& ends) {
    classes_ = plan.classes.size();
    blocks_ = block_threshold.size();
    const std::size_t padded = PaddedCount(classes_);
    std::vector<float> log_a(padded, -kInfinity), log_theta(padded, 0.0f), log_phi(padded, 0.0f), inv_alpha(padded, 1.0f);
    for (std::size_t k = 0; k < classes_; ++k) {
      log_a[k] = static_cast<float>(blocks[k][1]);
      log_theta[k] = static_cast<float>(blocks[k][2]);
      log_phi[k] = static_cast<float>(blocks[k][3]);
      inv_alpha[k] = static_cast<float>(1.0 / blocks[k][4]);
    }
    const std::size_t n = plan.segments.size();
    earliest_.assign((blocks_ + 1) * classes_, std::numeric_limits<double>::infinity());
    latest_.assign(blocks_ * classes_, -std::numeric_limits<double>::infinity());
    std::vector<float> forward(padded), backward(padded);
    // The float reach carries ~1e−6 relative error against the float log-dominances ReachMask
    // compares; a thousandth more (and 0.1 ms) keeps the bound on the safe side of both.
    const auto widen = [](float d) { return 1.001 * static_cast<double>(d) + 1e-4; };
    for (std::size_t b = blocks_; b-- > 0;) {
      const float threshold = block_threshold[b];
      const bool bounded = std::isfinite(threshold);
      for (std::size_t k = 0; bounded && k < padded; k += kLanes)
        avx2::ReachDistances(&log_a[k], &log_phi[k], &inv_alpha[k], threshold, &forward[k]);
      const double first_start = starts[b * kLanes];
      for (std::size_t k = 0; k < classes_; ++k) {
        const double own = bounded ? first_start - widen(forward[k]) : -std::numeric_limits<double>::infinity();
        earliest_[b * classes_ + k] = std::min(own, earliest_[(b + 1) * classes_ + k]);
      }
    }
    for (std::size_t b = 0; b < blocks_; ++b) {
      const float threshold = block_threshold[b];
      const bool bounded = std::isfinite(threshold);
      for (std::size_t k = 0; bounded && k < padded; k += kLanes)
        avx2::ReachDistances(&log_a[k], &log_theta[k], &inv_alpha[k], threshold, &backward[k]);
      const double last_end = ends[std::min(b * kLanes + kLanes, n) - 1];
      for (std::size_t k = 0; k < classes_; ++k) {
        const double own = bounded ? last_end + widen(backward[k]) : std::numeric_limits<double>::infinity();
        latest_[b * classes_ + k] = b == 0 ? own : std::max(own, latest_[(b - 1) * classes_ + k]);
      }
    }
  }
  // No territory of block b or later keeps a segment of class k centred at τ < this.
  double EarliestFrom(std::size_t b, int k) const { return earliest_[b * classes_ + static_cast<std::size_t>(k)]; }
  // No territory of block b or earlier keeps a segment of class k centred at τ > this.
  double LatestUpTo(std::size_t b, int k) const { return latest_[b * classes_ + static_cast<std::size_t>(k)]; }

 private:
  std::size_t classes_ = 0, blocks_ = 0;
  std::vector<double> earliest_, latest_;
};

// Everything SynthesisRuns needs per component, kept per thread: an hour's arrays are megabytes,
// and fresh ones cost a page fault per 4 KiB each time (as much as the scan itself).
struct Workspace {
  SegmentArrays segments;
  ClassReach reach;
  std::vector<double> low, high, starts, ends;
  std::vector<float> threshold, block_threshold;
};

}  // namespace

ValueRuns SynthesisRuns(const UtterancePlan& plan, const double* const* blocks) {
  if (!plan.covered) return {};
  if (!avx2::Available() || plan.times_s.empty()) return ReachedRuns(plan, blocks);
  ValueRuns runs;
  runs.first.resize(plan.segments.size());
  runs.length.resize(plan.segments.size());
  runs.total = SynthesisRunsInto(plan, blocks, runs.first.data(), runs.length.data());
  return runs;
}

std::int64_t SynthesisRunsInto(const UtterancePlan& plan, const double* const* blocks, std::int64_t* first_time,
                               std::int64_t* run_length) {
  if (!avx2::Available() || plan.times_s.empty()) {
    const ValueRuns runs = ReachedRuns(plan, blocks);
    std::copy(runs.first.begin(), runs.first.end(), first_time);
    std::copy(runs.length.begin(), runs.length.end(), run_length);
    return runs.total;
  }
  const std::size_t n = plan.segments.size();
  const std::size_t padded = PaddedCount(n);
  thread_local Workspace workspace;
  SegmentArrays& segments = workspace.segments;
  segments.Fill(plan, blocks, padded);
  // Territory c's part of the plan's times [low[c], high[c]] (the floors' edges, as ReachRanges
  // takes them), and the territory itself [starts[c], ends[c]] for the nearest points.
  const double front = plan.times_s.front(), back = plan.times_s.back();
  std::vector<double>& low = workspace.low;
  std::vector<double>& high = workspace.high;
  low.assign(padded, front);
  high.assign(padded, front);
  // (a window of eight may start at any territory: the scan arrays run eight past the blocks)
  std::vector<double>& starts = workspace.starts;
  std::vector<double>& ends = workspace.ends;
  starts.assign(padded + kLanes, std::numeric_limits<double>::infinity());
  ends.assign(padded + kLanes, std::numeric_limits<double>::infinity());
  // Only the plan's times are evaluated, so a territory's first and last time bound it as well
  // as its edges do, and more tightly: the floors and the nearest points are taken there (a
  // territory without times keeps its edges; nothing is evaluated in it).
  for (std::size_t c = 0; c < n; ++c) {
    const auto first = plan.segment_first_time[c], end = plan.segment_end_time[c];
    if (first < end) {
      low[c] = starts[c] = plan.times_s[static_cast<std::size_t>(first)];
      high[c] = ends[c] = plan.times_s[static_cast<std::size_t>(end - 1)];
    } else {
      low[c] = std::max(plan.territory_start[c], front);
      high[c] = std::min(plan.territory_end[c], back);
      starts[c] = plan.territory_start[c];
      ends[c] = plan.territory_end[c];
    }
  }
  // Thresholds floor_c − cut, eight territories at a time; the padding territories keep nothing.
  std::vector<float>& threshold = workspace.threshold;
  std::vector<float>& block_threshold = workspace.block_threshold;
  threshold.assign(padded + kLanes, kInfinity);
  block_threshold.assign(padded / kLanes, kInfinity);
  // (segment c + o − K is stored at c + o: the 2K + 1 segments around each territory are the
  // offsets o of one set of lanes)
  for (std::size_t c = 0; c < padded; c += kLanes) {
    float floor[kLanes];
    avx2::TerritoryFloors(&low[c], &high[c], segments.At(c), 2 * kFloorNeighbours + 1, floor);
    for (std::size_t j = 0; j < kLanes && c + j < n; ++j) {
      threshold[c + j] = FloatBelow(static_cast<double>(floor[j]) - plan.negligible_log_weight);
      block_threshold[c / kLanes] = std::min(block_threshold[c / kLanes], threshold[c + j]);
    }
  }
  ClassReach& reach = workspace.reach;
  reach.Fill(plan, blocks, block_threshold, starts, ends);
  const std::size_t block_count = padded / kLanes;
  std::int64_t total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int k = plan.segment_block[i];
    const avx2::ReachSegment segment = segments.Segment(i);
    // The block bounds give the farthest territory that could keep i on each side (plain
    // comparisons); from there, windows of eight territories are tested inward, one vector each,
    // and the first kept territory met is the end of the range. The bounds are tight enough that
    // one or two windows a side usually settle it, where scanning outward took three or four.
    std::size_t limit = (i + 1) / kLanes;  // first block that keeps nothing forward
    while (limit < block_count && reach.EarliestFrom(limit, k) <= segment.tau) ++limit;
    std::size_t floor_block = i / kLanes + 1;  // one past the last block that keeps nothing backward
    while (floor_block > 0 && reach.LatestUpTo(floor_block - 1, k) >= segment.tau) --floor_block;
    // The first window either way: forward [first, end) ending before `end`, backward
    // [back_first, back_end); both tested in one call where both exist (ReachMasks).
    std::size_t end = std::min(n, limit * kLanes);
    std::size_t first = std::max(i + 1, end >= kLanes ? end - kLanes : 0);
    std::size_t back_first = floor_block * kLanes;
    std::size_t back_end = std::min(i, back_first + kLanes);
    unsigned kept = 0, back_kept = 0;
    const auto window = [&](std::size_t from) { return avx2::ReachWindow{&starts[from], &ends[from], &threshold[from]}; };
    if (end > i + 1 && back_first < i) {
      avx2::ReachMasks(window(first), window(back_first), segment, &kept, &back_kept);
    } else {
      if (end > i + 1) kept = avx2::ReachMask(&starts[first], &ends[first], &threshold[first], segment);
      if (back_first < i) back_kept = avx2::ReachMask(&starts[back_first], &ends[back_first], &threshold[back_first], segment);
    }
    std::size_t hi = i, lo = i;
    while (end > i + 1) {
      kept &= (1u << (end - first)) - 1;
      if (kept) {
        hi = first + static_cast<std::size_t>(31 - __builtin_clz(kept));
        break;
      }
      end = first;
      first = std::max(i + 1, end >= kLanes ? end - kLanes : 0);
      if (end > i + 1) kept = avx2::ReachMask(&starts[first], &ends[first], &threshold[first], segment);
    }
    while (back_first < i) {
      back_kept &= (1u << (back_end - back_first)) - 1;
      if (back_kept) {
        lo = back_first + static_cast<std::size_t>(__builtin_ctz(back_kept));
        break;
      }
      back_first = back_end;
      back_end = std::min(i, back_first + kLanes);
      if (back_first < i) back_kept = avx2::ReachMask(&starts[back_first], &ends[back_first], &threshold[back_first], segment);
    }
    first_time[i] = plan.segment_first_time[lo];
    run_length[i] = plan.segment_end_time[hi] - first_time[i];
    total += run_length[i];
  }
  return total;
}

}  // namespace facecap::train

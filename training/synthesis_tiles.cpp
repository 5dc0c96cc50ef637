#include "training/synthesis_tiles.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "training/values_avx2.h"

namespace facecap::train {

TileIndex IndexTiles(const UtterancePlan& plan, RunView runs) {
  TileIndex index;
  const auto times = static_cast<std::int64_t>(plan.times_s.size());
  const auto tile_count = static_cast<std::size_t>((times + kValueTileTimes - 1) / kValueTileTimes);
  index.work.assign(tile_count, 0);
  index.first_segment.assign(tile_count, std::numeric_limits<std::int32_t>::max());
  index.end_segment.assign(tile_count, 0);
  for (std::size_t i = 0; i < runs.count; ++i) {
    if (runs.length[i] <= 0) continue;
    const auto end = runs.first[i] + runs.length[i];
    const auto segment = static_cast<std::int32_t>(i);
    for (auto tile = runs.first[i] / kValueTileTimes; tile * kValueTileTimes < end; ++tile) {
      const auto t = static_cast<std::size_t>(tile);
      index.work[t] += std::min(end, (tile + 1) * kValueTileTimes) - std::max(runs.first[i], tile * kValueTileTimes);
      index.first_segment[t] = std::min(index.first_segment[t], segment);
      index.end_segment[t] = segment + 1;  // segments come in ascending order
    }
  }
  for (std::size_t t = 0; t < tile_count; ++t) index.first_segment[t] = std::min(index.first_segment[t], index.end_segment[t]);
  return index;
}

bool TileRangesAvailable(const UtterancePlan& plan) { return plan.single_precision && avx2::Available(); }

namespace {

// One class's terms in the kernel's float form, converted as Avx2Tiles converts TilesOf's
// double terms (so the floats are the same bits).
struct ClassTerm {
  float log_a, theta, phi, alpha, target;
};

// Reused by every part a thread evaluates: no allocation once the largest tile has been seen.
struct TileBuffers {
  std::vector<ClassTerm> classes;
  std::vector<avx2::TileTerm> terms;
  std::vector<float> scratch;
  alignas(32) double padded_times[kValueTileTimes];
  alignas(32) float max_log[kValueTileTimes], numerator[kValueTileTimes], denominator[kValueTileTimes];
};

}  // namespace

void EvaluateTileRange(const UtterancePlan& plan, const double* const* blocks, RunView runs,
                       const TileIndex& index, std::size_t first_tile, std::size_t end_tile, double* values) {
  thread_local TileBuffers buffers;
  buffers.classes.resize(plan.classes.size());
  for (std::size_t b = 0; b < plan.classes.size(); ++b) {
    const double* p = blocks[b];
    buffers.classes[b] = {static_cast<float>(p[1]), static_cast<float>(std::exp(p[2])), static_cast<float>(std::exp(p[3])),
                          static_cast<float>(p[4]), static_cast<float>(p[0])};
  }
  const auto times = static_cast<std::int64_t>(plan.times_s.size());
  end_tile = std::min(end_tile, index.tile_count());
  for (std::size_t tile = first_tile; tile < end_tile; ++tile) {
    const auto begin = static_cast<std::int64_t>(tile) * kValueTileTimes;
    const auto end = std::min(begin + kValueTileTimes, times);
    const auto count = static_cast<std::int32_t>(end - begin);
    const std::int32_t lanes = (count + 7) & ~7;
    const double* tile_times = plan.times_s.data() + begin;
    if (lanes != count) {  // the last tile: its times padded with the last one (lanes never stored)
      std::copy_n(tile_times, count, buffers.padded_times);
      std::fill(buffers.padded_times + count, buffers.padded_times + lanes, tile_times[count - 1]);
      tile_times = buffers.padded_times;
    }
    buffers.terms.clear();
    std::int64_t scratch = 0;
    for (std::int32_t i = index.first_segment[tile]; i < index.end_segment[tile]; ++i) {
      const auto s = static_cast<std::size_t>(i);
      const std::int64_t lo = std::max(runs.first[s], begin) - begin, hi = std::min(runs.first[s] + runs.length[s], end) - begin;
      if (runs.length[s] <= 0 || lo >= hi) continue;
      const ClassTerm& c = buffers.classes[static_cast<std::size_t>(plan.segment_block[s])];
      buffers.terms.push_back({plan.segments[s].centre_s(), c.log_a, c.theta, c.phi, c.alpha, c.target,
                               static_cast<std::int32_t>(lo), static_cast<std::int32_t>(hi)});
      scratch += avx2::TileScratch(buffers.terms.back());
    }
    if (static_cast<std::int64_t>(buffers.scratch.size()) < scratch) buffers.scratch.resize(static_cast<std::size_t>(scratch));
    avx2::EvaluateTile(tile_times, lanes, buffers.terms.data(), buffers.terms.size(), buffers.scratch.data(),
                       buffers.max_log, buffers.numerator, buffers.denominator);
    for (std::int32_t j = 0; j < count; ++j)
      values[begin + j] = static_cast<double>(buffers.numerator[j] / buffers.denominator[j]);
  }
}

}  // namespace facecap::train

#pragma once
// Synthesis's tile evaluation without the whole utterance's tile lists. TilesOf (coarticulation_
// cost.h) stores, per component, every tile's segment list and a copy of every segment's terms:
// for an hour of labels that is megabytes per component, allocated fresh for each of the K
// components and touched once — the page faults cost as much as building the lists. Here each
// component keeps only, per tile, its work and the range of segments whose runs may reach it
// (TileIndex); a part of tiles then builds each tile's terms in a small per-thread buffer right
// before the AVX2 kernel reads them (EvaluateTileRange). The terms, their order (ascending
// segment) and their lanes are exactly TilesOf's, so the values are bit-identical to
// EvaluateTiles with the AVX2 kernel (tests/training/synthesis_tiles_test.cpp).
#include <cstdint>
#include <vector>

#include "training/coarticulation_cost.h"

namespace facecap::train {

// Runs (ValueRuns' first and length per segment) in storage the caller owns: synthesis keeps the
// K components' runs in one buffer advised for huge pages (synthesis.cpp) — as K fresh vectors
// they were ~1 400 small-page faults an hour, ~15 ms.
struct RunView {
  const std::int64_t* first = nullptr;
  const std::int64_t* length = nullptr;
  std::size_t count = 0;
  RunView() = default;
  RunView(const std::int64_t* f, const std::int64_t* l, std::size_t n) : first(f), length(l), count(n) {}
  RunView(const ValueRuns& runs) : first(runs.first.data()), length(runs.length.data()), count(runs.first.size()) {}  // NOLINT: a view of the runs
};

// Per tile of kValueTileTimes plan times: Σ of its segments' times inside it (TilesOf's
// tile_work) and the segments [first_segment, end_segment) among which are all whose runs reach
// it (every segment in between is checked again when the tile is evaluated).
struct TileIndex {
  std::vector<std::int64_t> work;
  std::vector<std::int32_t> first_segment, end_segment;
  std::size_t tile_count() const { return work.size(); }
};
TileIndex IndexTiles(const UtterancePlan& plan, RunView runs);

// True when EvaluateTileRange can run here (AVX2 + FMA, float plans); otherwise use TilesOf and
// EvaluateTiles.
bool TileRangesAvailable(const UtterancePlan& plan);

// Writes values[k] for the times of tiles [first_tile, end_tile) only, as EvaluateTiles with the
// AVX2 kernel would; `blocks` as for TilesOf. Requires TileRangesAvailable(plan).
void EvaluateTileRange(const UtterancePlan& plan, const double* const* blocks, RunView runs,
                       const TileIndex& index, std::size_t first_tile, std::size_t end_tile, double* values);

}  // namespace facecap::train

// Synthesis's tile evaluation from per-tile segment ranges (training/synthesis_tiles.h) against
// TilesOf + EvaluateTiles, the whole-utterance lists it replaces: on random utterances (fast and
// slow decay, the exponent shortcuts, overlapping segments, an hour into a take, a partial last
// tile) and with runs from SynthesisRuns and runs cut at tile edges at random (empty, short, long,
// out of order), the tile work is TilesOf's, every segment TilesOf lists for a tile lies in the
// tile's range, and the values are the same bits whether the tiles are evaluated in one call or in
// parts in any order.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "training/coarticulation_cost.h"
#include "training/synthesis_reach.h"
#include "training/synthesis_tiles.h"
#include "training/values_avx2.h"
#include "tests/test_support.h"
#include "tests/training/coarticulation_test_support.h"

namespace facecap::test {
namespace {

TEST(SynthesisTiles, RangesGiveTheBitsOfTheWholeUtteranceLists) {
  if (!train::avx2::Available()) GTEST_SKIP() << "no AVX2/FMA: synthesis uses TilesOf and EvaluateTiles";
  auto rng = Rng(29);
  int checked = 0;
  for (const double offset_s : {0.0, 3600.0})
    for (const bool overlapping : {false, true})
      for (const bool slow : {false, true})
        for (const bool random_runs : {false, true}) {
          const std::string name = std::string(slow ? "slow" : "fast") + (overlapping ? ", overlapping" : "") +
                                   (random_runs ? ", random runs" : ", SynthesisRuns") + ", offset " +
                                   std::to_string(static_cast<int>(offset_s)) + " s";
          std::vector<core::Segment> segments = RandomSegments(rng, 300);
          if (overlapping)
            for (std::size_t i = 1; i + 1 < segments.size(); i += 2)
              segments[i].end_s += 0.5 * (segments[i + 1].end_s - segments[i + 1].start_s);
          for (auto& s : segments) s.start_s += offset_s, s.end_s += offset_s;
          core::CohenMassaroParameters truth = TruthParameters(rng);
          if (slow)
            for (auto& p : truth.dominance) p = {p.magnitude, 3.0, 4.0, p.alpha};
          truth.dominance[1].alpha = 0.5;  // the kernel's exponent shortcuts
          truth.dominance[4].alpha = 2.0;
          const double fps = 60.0;
          std::vector<std::int64_t> rows;
          for (auto f = static_cast<std::int64_t>(std::ceil(offset_s * fps)); f / fps < segments.back().end_s; ++f)
            rows.push_back(f);
          auto plan = train::UtterancePlan::Make(segments, rows, fps);
          plan.negligible_log_weight = train::kSynthesisLogWeight;
          plan.single_precision = true;
          ASSERT_TRUE(plan.covered) << name;
          ASSERT_TRUE(train::TileRangesAvailable(plan));
          const auto times = static_cast<std::int64_t>(plan.rows.size());
          ASSERT_NE(times % train::kValueTileTimes, 0) << name << ": the last tile should be partial";
          const ParameterBlocks blocks(plan, truth);
          const train::ValueRuns runs = random_runs ? EdgeRuns(rng, plan.segments.size(), times, 100, 400)
                                                    : train::SynthesisRuns(plan, blocks.pointers.data());
          const train::ValueTiles tiles = train::TilesOf(plan, blocks.pointers.data(), runs);
          const train::TileIndex index = train::IndexTiles(plan, runs);
          ASSERT_EQ(index.tile_count(), tiles.tile_count()) << name;
          EXPECT_EQ(index.work, tiles.tile_work) << name;
          for (std::size_t tile = 0; tile < tiles.tile_count(); ++tile)
            for (auto e = tiles.tile_start[tile]; e < tiles.tile_start[tile + 1]; ++e) {
              const int segment = tiles.segments[static_cast<std::size_t>(e)];
              EXPECT_GE(segment, index.first_segment[tile]) << name << ", tile " << tile;
              EXPECT_LT(segment, index.end_segment[tile]) << name << ", tile " << tile;
            }
          std::vector<double> lists(plan.rows.size(), -1.0), whole(plan.rows.size(), -2.0), parts(plan.rows.size(), -3.0);
          train::EvaluateTiles(plan, runs, tiles, 0, tiles.tile_count(), lists.data(), train::ValuesKernel::kAuto);
          train::EvaluateTileRange(plan, blocks.pointers.data(), runs, index, 0, index.tile_count(), whole.data());
          EXPECT_EQ(whole, lists) << name;  // bit for bit
          // Parts of random sizes, evaluated last part first (the thread pool's order is any order).
          std::vector<std::size_t> cuts{0, index.tile_count()};
          std::uniform_int_distribution<std::size_t> cut(1, index.tile_count() - 1);
          for (int c = 0; c < 3; ++c) cuts.push_back(cut(rng));
          std::sort(cuts.begin(), cuts.end());
          for (std::size_t p = cuts.size() - 1; p-- > 0;)
            train::EvaluateTileRange(plan, blocks.pointers.data(), runs, index, cuts[p], cuts[p + 1], parts.data());
          EXPECT_EQ(parts, lists) << name;
          EXPECT_TRUE(std::all_of(whole.begin(), whole.end(), [](double z) { return std::isfinite(z); })) << name;
          ++checked;
        }
  EXPECT_EQ(checked, 16);
}

}  // namespace
}  // namespace facecap::test

// The values-only kernels of synthesis: the AVX2 exp and log against the standard library, and
// the AVX2 and portable evaluations against each other and against core's exact evaluator, for
// every exponent shortcut (α = 0.5, 1, 2 and general), slow decays whose reach spans many
// territories, and times an hour into a take; the tiled evaluation (log-dominance and sums fused
// per tile of kValueTileTimes) against a scalar reference of the same terms, with runs that start
// and end on tile edges, cross them, are empty or shorter than a vector.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "training/coarticulation_cost.h"
#include "training/values_avx2.h"
#include "tests/test_support.h"
#include "tests/training/coarticulation_test_support.h"

namespace facecap::test {
namespace {

TEST(Avx2Kernel, ExpAndLogMatchTheStandardLibrary) {
  if (!train::avx2::Available()) GTEST_SKIP() << "this CPU has no AVX2/FMA; the portable kernel runs instead";
  auto rng = Rng(11);
  std::uniform_real_distribution<float> exponent(-87.0f, 88.0f), magnitude(-30.0f, 30.0f);
  double worst_exp = 0, worst_log = 0;
  for (int i = 0; i < 100000; ++i) {
    const float x = exponent(rng);
    const double truth = std::exp(static_cast<double>(x));
    worst_exp = std::max(worst_exp, std::abs(train::avx2::Exp(x) - truth) / truth);
    const float y = std::pow(10.0f, magnitude(rng));
    worst_log = std::max(worst_log, std::abs(train::avx2::Log(y) - std::log(static_cast<double>(y))) /
                                        std::max(1.0, std::abs(std::log(static_cast<double>(y)))));
  }
  EXPECT_LT(worst_exp, 4e-7);  // a couple of float ulps
  EXPECT_LT(worst_log, 4e-7);
  EXPECT_EQ(train::avx2::Exp(0.0f), 1.0f);
  EXPECT_LT(train::avx2::Exp(-1000.0f), 1e-37f);  // clamps: a far segment's weight, ~0 not NaN
  EXPECT_NEAR(train::avx2::Log(1.0f), 0.0f, 1e-7f);
}

struct Case {
  std::vector<core::Segment> segments;
  std::vector<std::int64_t> rows;
  core::CohenMassaroParameters truth;
};

// Random utterances starting `offset_s` into a take, with exponents drawn from the shortcuts the
// kernels special-case and general values; `slow` gives long reach (little pruning).
Case MakeCase(std::mt19937_64& rng, double fps, double offset_s, bool slow) {
  Case c;
  c.segments = RandomSegments(rng, 60);
  for (auto& s : c.segments) {
    s.start_s += offset_s;
    s.end_s += offset_s;
  }
  const auto first = static_cast<std::int64_t>(std::ceil(offset_s * fps));
  for (std::int64_t f = first; f / fps < c.segments.back().end_s; ++f) c.rows.push_back(f);
  c.truth = TruthParameters(rng);
  const double shortcuts[] = {0.5, 1.0, 2.0};
  for (std::size_t v = 0; v < c.truth.dominance.size(); ++v) {
    auto& d = c.truth.dominance[v];
    if (v < 3) d.alpha = shortcuts[v];
    if (slow) d = {d.magnitude, 3.0, 4.0, d.alpha};
  }
  return c;
}

// The parameter blocks of plan.classes under `truth`, and the pointers EvaluatePlan takes.
struct PlanBlocks {
  std::vector<std::array<double, train::kClassBlockSize>> blocks;
  std::vector<const double*> pointers;
  PlanBlocks(const train::UtterancePlan& plan, const core::CohenMassaroParameters& truth) : blocks(plan.classes.size()) {
    for (std::size_t b = 0; b < plan.classes.size(); ++b) {
      const auto v = static_cast<std::size_t>(plan.classes[b]);
      train::ToBlock(truth.target[v], truth.dominance[v], blocks[b].data());
      pointers.push_back(blocks[b].data());
    }
  }
};

std::vector<double> Evaluate(const train::UtterancePlan& plan, const core::CohenMassaroParameters& truth,
                             train::ValuesKernel kernel) {
  const PlanBlocks blocks(plan, truth);
  std::vector<double> z(plan.rows.size());
  train::EvaluateRuns(plan, blocks.pointers.data(), train::ReachedRuns(plan, blocks.pointers.data()), z.data(), kernel);
  return z;
}

TEST(ValuesKernels, Avx2AndPortableAgreeWithTheExactEvaluator) {
  auto rng = Rng(12);
  int cases = 0;
  for (const double offset_s : {0.0, 3600.0})
    for (const bool slow : {false, true}) {
      const Case c = MakeCase(rng, 60.0, offset_s, slow);
      auto plan = train::UtterancePlan::Make(c.segments, c.rows, 60.0);
      plan.negligible_log_weight = train::kSynthesisLogWeight;
      plan.single_precision = true;
      ASSERT_TRUE(plan.covered);
      const auto automatic = Evaluate(plan, c.truth, train::ValuesKernel::kAuto);
      const auto portable = Evaluate(plan, c.truth, train::ValuesKernel::kPortable);
      const Eigen::VectorXd exact = core::EvaluateCohenMassaro(c.truth, c.segments, plan.times_s);
      double worst_auto = 0, worst_portable = 0, worst_between = 0;
      for (std::size_t k = 0; k < plan.rows.size(); ++k) {
        const double e = exact[static_cast<Eigen::Index>(k)];
        worst_auto = std::max(worst_auto, std::abs(automatic[k] - e));
        worst_portable = std::max(worst_portable, std::abs(portable[k] - e));
        worst_between = std::max(worst_between, std::abs(automatic[k] - portable[k]));
      }
      // Targets span ±40; a FAPU is ~1 score unit, files round to whole FAPU.
      const std::string name = "offset " + std::to_string(static_cast<int>(offset_s)) + " s, " + (slow ? "slow" : "fast");
      EXPECT_LT(worst_auto, 1e-3) << name;
      EXPECT_LT(worst_portable, 1e-3) << name;
      EXPECT_LT(worst_between, 1e-4) << name;  // measured ≤ 8e-6
      if (train::avx2::Available()) {
        EXPECT_GT(worst_between, 0.0) << name << ": both calls ran the same kernel";
      }
      std::printf("%s: worst %.3g (auto) %.3g (portable) %.3g (between)\n", name.c_str(), worst_auto, worst_portable, worst_between);
      ++cases;
    }
  EXPECT_EQ(cases, 4);
}

TEST(ValuesKernels, RunsCoverEveryTimeAndGrowWithReach) {
  auto rng = Rng(13);
  const Case fast = MakeCase(rng, 60.0, 0.0, false);
  Case slow = fast;
  for (auto& d : slow.truth.dominance) d = {d.magnitude, 3.0, 4.0, d.alpha};
  auto plan = train::UtterancePlan::Make(fast.segments, fast.rows, 60.0);
  plan.negligible_log_weight = train::kSynthesisLogWeight;
  plan.single_precision = true;
  const auto runs_of = [&](const core::CohenMassaroParameters& truth) {
    const PlanBlocks blocks(plan, truth);
    return train::ReachedRuns(plan, blocks.pointers.data());
  };
  const auto fast_runs = runs_of(fast.truth), slow_runs = runs_of(slow.truth);
  ASSERT_EQ(fast_runs.first.size(), plan.segments.size());
  // Every segment's run holds its own territory's times, so every time is covered.
  std::vector<int> covered(plan.rows.size(), 0);
  for (std::size_t i = 0; i < fast_runs.first.size(); ++i) {
    EXPECT_LE(fast_runs.first[i], plan.segment_first_time[i]) << "segment " << i;
    EXPECT_GE(fast_runs.first[i] + fast_runs.length[i], plan.segment_end_time[i]) << "segment " << i;
    for (auto k = fast_runs.first[i]; k < fast_runs.first[i] + fast_runs.length[i]; ++k) ++covered[static_cast<std::size_t>(k)];
  }
  for (std::size_t k = 0; k < covered.size(); ++k) ASSERT_GE(covered[k], 1) << "time " << k;
  // Slow decay reaches much further: more work, and it is what the scheduler sorts by.
  EXPECT_GT(slow_runs.total, 3 * fast_runs.total);
}

// The scalar reference of EvaluateRuns: per time, every segment whose run holds it, in double
// with std::pow, normalised by the largest log-dominance.
std::vector<double> ScalarReference(const train::UtterancePlan& plan, const core::CohenMassaroParameters& truth,
                                    const train::ValueRuns& runs) {
  std::vector<double> z(plan.rows.size());
  for (std::size_t k = 0; k < z.size(); ++k) {
    const double t = plan.times_s[k];
    std::vector<double> log_dominance, target;
    for (std::size_t i = 0; i < plan.segments.size(); ++i) {
      const auto first = static_cast<std::size_t>(runs.first[i]);
      if (k < first || k >= first + static_cast<std::size_t>(runs.length[i])) continue;
      const auto v = static_cast<std::size_t>(plan.segments[i].viseme);
      const auto& d = truth.dominance[v];
      const double tau = plan.segments[i].centre_s();
      const double rate = t < tau ? d.theta : d.phi;
      log_dominance.push_back(std::log(d.magnitude) - rate * std::pow(std::abs(t - tau), d.alpha));
      target.push_back(truth.target[v]);
    }
    const double m = *std::max_element(log_dominance.begin(), log_dominance.end());
    double numerator = 0, denominator = 0;
    for (std::size_t j = 0; j < target.size(); ++j) {
      const double w = std::exp(log_dominance[j] - m);
      numerator += w * target[j];
      denominator += w;
    }
    z[k] = numerator / denominator;
  }
  return z;
}

TEST(ValuesTiles, FusedTilesEqualTheScalarReference) {
  auto rng = Rng(14);
  int checked = 0;
  for (const double offset_s : {0.0, 3600.0}) {
    Case c = MakeCase(rng, 60.0, offset_s, false);
    // 3 whole tiles and a partial one of 37 times (not a multiple of 8).
    c.rows.resize(std::min<std::size_t>(c.rows.size(), 3 * train::kValueTileTimes + 37));
    ASSERT_EQ(c.rows.size(), 3 * train::kValueTileTimes + 37);
    auto plan = train::UtterancePlan::Make(c.segments, c.rows, 60.0);
    const PlanBlocks blocks(plan, c.truth);
    const train::ValueRuns runs = EdgeRuns(rng, plan.segments.size(), static_cast<std::int64_t>(plan.rows.size()));
    const std::vector<double> reference = ScalarReference(plan, c.truth, runs);
    const auto worst_against_reference = [&](const std::vector<double>& z) {
      double worst = 0;
      for (std::size_t k = 0; k < z.size(); ++k)
        worst = std::max(worst, std::abs(z[k] - reference[k]) / std::max(1.0, std::abs(reference[k])));
      return worst;
    };
    // Double precision (training's values): the reference's terms exactly, to rounding.
    std::vector<double> fused(plan.rows.size());
    train::EvaluateRuns(plan, blocks.pointers.data(), runs, fused.data());
    EXPECT_LT(worst_against_reference(fused), 1e-9) << "offset " << offset_s;
    // Float (synthesis), AVX2 and portable: within a float's rounding of the weights.
    plan.single_precision = true;
    for (const auto kernel : {train::ValuesKernel::kAuto, train::ValuesKernel::kPortable}) {
      std::vector<double> z(plan.rows.size());
      train::EvaluateRuns(plan, blocks.pointers.data(), runs, z.data(), kernel);
      EXPECT_LT(worst_against_reference(z), 2e-5) << "offset " << offset_s;
      // Tiles evaluated in separate calls (synthesis's parts on several threads) give the same bits.
      const train::ValueTiles tiles = train::TilesOf(plan, blocks.pointers.data(), runs);
      ASSERT_EQ(tiles.tile_count(), 4u);
      std::vector<double> parts(plan.rows.size(), -1.0);
      for (const auto& [first, end] : {std::pair<std::size_t, std::size_t>{2, 4}, {0, 1}, {1, 2}})
        train::EvaluateTiles(plan, runs, tiles, first, end, parts.data(), kernel);
      EXPECT_EQ(parts, z) << "offset " << offset_s;
      ++checked;
    }
    // Each tile lists exactly the segments whose runs reach it, in segment order.
    const train::ValueTiles tiles = train::TilesOf(plan, blocks.pointers.data(), runs);
    for (std::size_t tile = 0; tile < tiles.tile_count(); ++tile) {
      const auto begin = static_cast<std::int64_t>(tile) * train::kValueTileTimes;
      const auto end = std::min(begin + train::kValueTileTimes, static_cast<std::int64_t>(plan.rows.size()));
      std::vector<int> expected;
      std::int64_t work = 0;
      for (std::size_t i = 0; i < runs.first.size(); ++i) {
        const auto overlap = std::min(end, runs.first[i] + runs.length[i]) - std::max(begin, runs.first[i]);
        if (overlap > 0) expected.push_back(static_cast<int>(i)), work += overlap;
      }
      const std::vector<int> listed(tiles.segments.begin() + tiles.tile_start[tile], tiles.segments.begin() + tiles.tile_start[tile + 1]);
      EXPECT_EQ(listed, expected) << "tile " << tile;
      EXPECT_EQ(tiles.tile_work[tile], work) << "tile " << tile;
    }
  }
  EXPECT_EQ(checked, 4);
}

// The pruning bounds' vector calls against the per-lane loops they replace (synthesis_reach.cpp
// before session 30): TerritoryFloors against LogDominanceLanes at each territory's far edge (and
// near edge where τ lies inside), ReachMasks against two ReachMask calls — the same bits, on
// random territories an hour into a take with segments before, inside and after them.
TEST(Avx2Kernel, FloorsAndPairedMasksGiveTheBitsOfTheLaneLoops) {
  if (!train::avx2::Available()) GTEST_SKIP() << "this CPU has no AVX2/FMA; synthesis uses ReachedRuns";
  auto rng = Rng(16);
  std::uniform_real_distribution<double> start(3600.0, 3601.0), length(0.0, 0.15), offset(-0.4, 0.4);
  std::uniform_real_distribution<float> log_a(-1.0f, 1.0f), rate(0.5f, 60.0f), alpha(0.5f, 2.0f), threshold(-40.0f, 1.0f);
  constexpr int kOffsets = 7;
  int inside = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    double low[8], high[8], starts[16], ends[16];
    float thresholds[16];
    for (int j = 0; j < 8; ++j) low[j] = start(rng), high[j] = low[j] + length(rng);
    for (int j = 0; j < 16; ++j) starts[j] = start(rng), ends[j] = starts[j] + length(rng), thresholds[j] = threshold(rng);
    std::vector<double> tau(8 + kOffsets);
    std::vector<float> a(tau.size()), theta(tau.size()), phi(tau.size()), exponent(tau.size());
    for (std::size_t i = 0; i < tau.size(); ++i) {
      tau[i] = low[i % 8] + offset(rng);
      a[i] = log_a(rng), theta[i] = rate(rng), phi[i] = rate(rng), exponent[i] = alpha(rng);
    }
    if (trial % 4 == 0) a[3] = -std::numeric_limits<float>::infinity();  // a padding slot
    float expected[8], floors[8];
    std::fill_n(expected, 8, -std::numeric_limits<float>::infinity());
    for (int o = 0; o < kOffsets; ++o) {
      const train::avx2::LaneSegments at{&tau[o], &a[o], &theta[o], &phi[o], &exponent[o]};
      double far[8], near[8];
      bool any_inside = false;
      for (int j = 0; j < 8; ++j) {
        far[j] = tau[o + j] >= high[j] ? low[j] : high[j];
        near[j] = tau[o + j] <= low[j] ? high[j] : low[j];
        any_inside = any_inside || (tau[o + j] > low[j] && tau[o + j] < high[j]);
      }
      float at_far[8], at_near[8];
      train::avx2::LogDominanceLanes(far, at, at_far);
      if (any_inside) {
        train::avx2::LogDominanceLanes(near, at, at_near);
        for (int j = 0; j < 8; ++j) at_far[j] = std::min(at_far[j], at_near[j]);
      }
      inside += any_inside;
      for (int j = 0; j < 8; ++j) expected[j] = std::max(expected[j], at_far[j]);
    }
    train::avx2::TerritoryFloors(low, high, {tau.data(), a.data(), theta.data(), phi.data(), exponent.data()}, kOffsets, floors);
    for (int j = 0; j < 8; ++j) ASSERT_EQ(floors[j], expected[j]) << "trial " << trial << ", lane " << j;
    const train::avx2::ReachSegment segment{tau[0], a[0], theta[0], phi[0], exponent[0]};
    unsigned forward = 0, backward = 0;
    train::avx2::ReachMasks({starts, ends, thresholds}, {starts + 8, ends + 8, thresholds + 8}, segment, &forward, &backward);
    EXPECT_EQ(forward, train::avx2::ReachMask(starts, ends, thresholds, segment)) << "trial " << trial;
    EXPECT_EQ(backward, train::avx2::ReachMask(starts + 8, ends + 8, thresholds + 8, segment)) << "trial " << trial;
  }
  EXPECT_GT(inside, 100);  // the near-edge branch ran
}

// Synthesis's FAPs from its scores (avx2::MultiplyRows) against Eigen's product: row counts that are
// and are not multiples of the kernel's eight rows, output counts that are not multiples of its
// four, a slice of rows out of larger matrices (strides), and the mean added.
TEST(Avx2Kernel, MultiplyRowsIsTheMatrixProductPlusTheMean) {
  if (!train::avx2::Available()) GTEST_SKIP() << "this CPU has no AVX2/FMA; synthesis uses Eigen's product";
  auto rng = Rng(15);
  std::uniform_real_distribution<double> value(-40.0, 40.0);
  const auto random = [&](Eigen::Index rows, Eigen::Index cols) {
    Eigen::MatrixXd m(rows, cols);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = value(rng);
    return m;
  };
  int checked = 0;
  for (const int inner : {1, 3, 10})
    for (const int outputs : {1, 4, 38})
      for (const Eigen::Index rows : {1, 7, 8, 255, 256, 257, 1000}) {
        const Eigen::MatrixXd scores = random(rows + 5, inner), components = random(inner, outputs);
        const Eigen::VectorXd mean = random(outputs, 1);
        Eigen::MatrixXd out = Eigen::MatrixXd::Constant(rows + 9, outputs, -1e300);
        const Eigen::Index first = 3, at = 2;  // rows [3, 3 + rows) of the scores into rows [2, 2 + rows)
        train::avx2::MultiplyRows({scores.data() + first, scores.outerStride(), components.data(), mean.data(), inner,
                                   outputs, rows, out.data() + at, out.outerStride()});
        const Eigen::MatrixXd expected = (scores.middleRows(first, rows) * components).rowwise() + mean.transpose();
        const double worst = (out.middleRows(at, rows) - expected).cwiseAbs().maxCoeff();
        // Sums of ≤ 10 products of ±40 values: a few ulps of ~2e4.
        EXPECT_LT(worst, 1e-10) << inner << " × " << outputs << ", " << rows << " rows";
        EXPECT_EQ(out.topRows(at).maxCoeff(), -1e300) << "wrote before the rows";
        EXPECT_EQ(out.bottomRows(out.rows() - at - rows).maxCoeff(), -1e300) << "wrote past the rows";
        ++checked;
      }
  EXPECT_EQ(checked, 63);
}

}  // namespace
}  // namespace facecap::test

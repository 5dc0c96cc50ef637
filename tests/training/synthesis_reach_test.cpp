// Synthesis's pruning bounds (training/synthesis_reach.h) against ReachedRuns, the territory-by-
// territory scan they replace: on random utterances (fast and slow decay, a class falling off a
// cliff on one side, a class as flat as the reach bound allows, overlapping segments, an hour
// into a take, several hundred segments so that the block bounds matter) the runs SynthesisRuns
// gives are never much longer than the scan's, every term of the scan's runs they leave out is
// below its time's largest log-dominance − cut, the values move by no more than that left-out
// weight allows, and they agree with the exact evaluator (with overlapping segments, with the
// exact evaluator only: there the scan can drop a term that matters, and these runs do not).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "training/coarticulation_cost.h"
#include "training/synthesis_reach.h"
#include "training/values_avx2.h"
#include "tests/test_support.h"
#include "tests/training/coarticulation_test_support.h"

namespace facecap::test {
namespace {

enum class Shape { kFast, kSlow, kCliff, kFlat };

struct Case {
  std::string name;
  std::vector<core::Segment> segments;
  core::CohenMassaroParameters truth;
};

Case MakeCase(std::mt19937_64& rng, Shape shape, double offset_s, bool overlapping) {
  Case c;
  c.segments = RandomSegments(rng, 400);
  if (overlapping)  // every other segment reaches into the next one (starts and ends stay ordered)
    for (std::size_t i = 1; i + 1 < c.segments.size(); i += 2) c.segments[i].end_s += 0.5 * (c.segments[i + 1].end_s - c.segments[i + 1].start_s);
  for (auto& s : c.segments) {
    s.start_s += offset_s;
    s.end_s += offset_s;
  }
  c.truth = TruthParameters(rng);
  auto& d = c.truth.dominance;
  if (shape == Shape::kSlow)
    for (auto& p : d) p = {p.magnitude, 3.0, 4.0, p.alpha};
  if (shape == Shape::kCliff) d[2] = {d[2].magnitude, 1e8, d[2].phi, 1.3};  // anticipation falls off a cliff
  if (shape == Shape::kFlat) d[3] = {2.0, 6.0, 6.0, 0.5};  // the reach bound's flattest class: 4 s either way
  d[1].alpha = 0.5;  // the exponent shortcuts of the tile kernel
  d[4].alpha = 2.0;
  const char* names[] = {"fast", "slow", "cliff", "flat"};
  c.name = std::string(names[static_cast<int>(shape)]) + (overlapping ? ", overlapping" : "") + ", offset " +
           std::to_string(static_cast<int>(offset_s)) + " s";
  return c;
}

TEST(SynthesisReach, RunsLeaveOutOnlyNegligibleTermsOfTheScannedRuns) {
  if (!train::avx2::Available()) GTEST_SKIP() << "no AVX2/FMA: SynthesisRuns is ReachedRuns itself";
  auto rng = Rng(31);
  int cases = 0;
  for (const Shape shape : {Shape::kFast, Shape::kSlow, Shape::kCliff, Shape::kFlat})
    for (const double offset_s : {0.0, 3600.0})
      for (const bool overlapping : {false, true}) {
        const Case c = MakeCase(rng, shape, offset_s, overlapping);
        std::vector<std::int64_t> rows;
        const double fps = 60.0;
        for (auto f = static_cast<std::int64_t>(std::ceil(offset_s * fps)); f / fps < c.segments.back().end_s; ++f)
          rows.push_back(f);
        auto plan = train::UtterancePlan::Make(c.segments, rows, fps);
        plan.negligible_log_weight = train::kSynthesisLogWeight;
        plan.single_precision = true;
        ASSERT_TRUE(plan.covered) << c.name;
        const ParameterBlocks blocks(plan, c.truth);
        const train::ValueRuns scanned = train::ReachedRuns(plan, blocks.pointers.data());
        const train::ValueRuns runs = train::SynthesisRuns(plan, blocks.pointers.data());
        ASSERT_EQ(runs.first.size(), plan.segments.size()) << c.name;
        // SynthesisRuns takes a territory's floor and nearest point at its first and last plan time
        // (only times are evaluated), where the scan takes its edges: so its runs may be shorter,
        // but what they leave out of the scan's runs must be negligible at every time it leaves —
        // below the time's largest log-dominance − cut (in double with std::pow; 1e−3 of slack for
        // the float bounds). Where segments overlap, the scan takes the wrong side of a neighbour's
        // centre (it evaluates at the territory's start, not at its point nearest to τ) and can
        // drop a term that matters: there only the exact evaluator judges.
        const auto log_dominance = [&](std::size_t i, double t) {
          const auto& d = c.truth.dominance[static_cast<std::size_t>(plan.segments[i].viseme)];
          const double tau = plan.segments[i].centre_s();
          return std::log(d.magnitude) - (t < tau ? d.theta : d.phi) * std::pow(std::abs(t - tau), d.alpha);
        };
        const auto holds = [](const train::ValueRuns& r, std::size_t i, std::int64_t k) {
          return k >= r.first[i] && k < r.first[i] + r.length[i];
        };
        std::vector<double> largest(plan.rows.size(), -std::numeric_limits<double>::infinity());
        for (std::size_t i = 0; i < runs.first.size(); ++i)
          for (std::int64_t k = std::min(runs.first[i], scanned.first[i]);
               k < std::max(runs.first[i] + runs.length[i], scanned.first[i] + scanned.length[i]); ++k)
            if (holds(runs, i, k) || holds(scanned, i, k))
              largest[static_cast<std::size_t>(k)] = std::max(largest[static_cast<std::size_t>(k)], log_dominance(i, plan.times_s[static_cast<std::size_t>(k)]));
        // Per time, the weight (relative to the largest) of the scan's terms these runs leave out:
        // z can move by at most that times the targets' spread (80).
        std::vector<double> left_out(plan.rows.size(), 0.0);
        std::int64_t total = 0, differing = 0, dropped = 0;
        for (std::size_t i = 0; i < runs.first.size(); ++i) {
          for (auto k = scanned.first[i]; k < scanned.first[i] + scanned.length[i]; ++k) {
            if (holds(runs, i, k)) continue;
            const auto at = static_cast<std::size_t>(k);
            const double l = log_dominance(i, plan.times_s[at]);
            if (!overlapping) {
              EXPECT_LT(l, largest[at] - plan.negligible_log_weight + 1e-3) << c.name << ", segment " << i << ", time " << k;
            }
            left_out[at] += std::exp(l - largest[at]);
            ++dropped;
          }
          differing += runs.first[i] != scanned.first[i] || runs.length[i] != scanned.length[i];
          total += runs.length[i];
        }
        EXPECT_EQ(runs.total, total) << c.name;
        // The same criterion, on times instead of territory edges: never much more than the scan.
        EXPECT_LE(runs.total, scanned.total + scanned.total / 100) << c.name;
        std::vector<double> z(plan.rows.size()), z_scanned(plan.rows.size());
        train::EvaluateRuns(plan, blocks.pointers.data(), runs, z.data());
        train::EvaluateRuns(plan, blocks.pointers.data(), scanned, z_scanned.data());
        const Eigen::VectorXd exact = core::EvaluateCohenMassaro(c.truth, c.segments, plan.times_s);
        double worst_between = 0, worst_exact = 0;
        for (std::size_t k = 0; k < z.size(); ++k) {
          worst_between = std::max(worst_between, std::abs(z[k] - z_scanned[k]));
          worst_exact = std::max(worst_exact, std::abs(z[k] - exact[static_cast<Eigen::Index>(k)]));
          // Targets span ±40 score units: the left-out weight moves z by at most 80 times it, plus
          // the float kernel's rounding (≤ 8e−6 measured, values_kernel_test).
          if (!overlapping) {
            EXPECT_LE(std::abs(z[k] - z_scanned[k]), 80.0 * left_out[k] + 1e-4) << c.name << ", time " << k;
          }
        }
        // Files round FAPs to whole FAPU (~1 score unit).
        if (!overlapping) {
          EXPECT_LT(worst_between, 1e-3) << c.name;
        }
        EXPECT_LT(worst_exact, 1e-3) << c.name;
        std::printf("%s: %.1f terms per frame (scan %.1f), %lld runs differ, %lld of the scan's terms left out, worst %.2g "
                    "against the scan's values, %.2g against exact\n",
                    c.name.c_str(), static_cast<double>(runs.total) / static_cast<double>(plan.rows.size()),
                    static_cast<double>(scanned.total) / static_cast<double>(plan.rows.size()),
                    static_cast<long long>(differing), static_cast<long long>(dropped), worst_between, worst_exact);
        ++cases;
      }
  EXPECT_EQ(cases, 16);
}

TEST(SynthesisReach, UnorderedPlansHaveNoRuns) {
  auto rng = Rng(32);
  auto segments = RandomSegments(rng, 20);
  std::swap(segments[3], segments[7]);
  const auto plan = train::UtterancePlan::Make(segments, Rows(segments, 60.0), 60.0);
  ASSERT_FALSE(plan.covered);
  const ParameterBlocks blocks(plan, TruthParameters(rng));
  EXPECT_TRUE(train::SynthesisRuns(plan, blocks.pointers.data()).first.empty());
}

}  // namespace
}  // namespace facecap::test

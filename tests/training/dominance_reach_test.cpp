// The dominance reach bound (FitOptions::max_reach_s, docs/model.md "Reach"): the lower bound on
// log θ and log φ keeps every α's reach within R; both solvers keep every class of a fit inside
// it, also when the data come from a class whose dominance is nearly flat; and synthesis's pruned
// float evaluation stays within its documented error of the exact evaluator on random bounded
// models, on the flattest class the bound allows and on an unbounded flat class (a model trained
// before the bound), while the bound keeps the terms per frame independent of the utterance length.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "training/coarticulation_cost.h"
#include "training/coarticulation_fit.h"
#include "tests/test_support.h"
#include "tests/training/coarticulation_test_support.h"

namespace facecap::test {
namespace {

TEST(DominanceReach, MinimumLogRateBoundsTheReachForEveryAlpha) {
  EXPECT_EQ(train::MinimumLogRate(0.0), -std::numeric_limits<double>::infinity());
  for (const double reach : {0.25, 0.5, 1.0, 2.0}) {
    const double rate = std::exp(train::MinimumLogRate(reach));
    for (double alpha = core::kMinDominanceAlpha; alpha <= core::kMaxDominanceAlpha + 1e-9; alpha += 0.125) {
      EXPECT_LE(train::DominanceReach(rate, alpha), reach * (1 + 1e-12)) << "R " << reach << ", alpha " << alpha;
      if (reach == 1.0) {
        EXPECT_NEAR(train::DominanceReach(rate, alpha), 1.0, 1e-12) << "alpha " << alpha;
      }
    }
  }
  // At R = 1 s the bound is the pruning depth itself: θ ≥ 12 s^−α.
  EXPECT_NEAR(std::exp(train::MinimumLogRate(1.0)), train::kSynthesisLogWeight, 1e-12);
}

using Synthetic = SyntheticUtterances;

// Noisy utterances from a truth whose class 3 is (with `flat`) nearly flat (its log-dominance falls by 12 only
// after 58 s before the centre and 22 s after it), as the unbounded paper-scale fits produced.
// Without `flat`, every class of the truth is within a 1 s reach (rates 20–60 s^−α).
enum class Class3 { kLikeTheOthers, kFlat, kInstant };
Synthetic MakeData(std::mt19937_64& rng, double sigma, Class3 class3) {
  core::CohenMassaroParameters truth = TruthParameters(rng);
  if (class3 == Class3::kFlat) truth.dominance[3] = {0.05, 1.6, 2.6, 0.5};
  // A class that only the frames within 1 ms of its centre see (θ = 10¹⁴ at α = 4), and strongly:
  // the fit wants its rates beyond any bound.
  if (class3 == Class3::kInstant) {
    truth.dominance[3] = {50.0, 1e14, 1e14, 4.0};
    truth.target[3] = 200.0;
  }
  return MakeSyntheticUtterances(rng, truth, /*train_count=*/24, /*heldout_count=*/8, sigma);
}

double WorstReach(const core::CohenMassaroParameters& p) {
  double worst = 0;
  for (const auto& d : p.dominance)
    worst = std::max({worst, train::DominanceReach(d.theta, d.alpha), train::DominanceReach(d.phi, d.alpha)});
  return worst;
}

// Every fit method keeps the bounds (the Schur and variable-projection ones by their own active set).
constexpr train::FitOptions::Method kMethods[] = {
    train::FitOptions::Method::kLevenbergMarquardt, train::FitOptions::Method::kQuasiNewton,
    train::FitOptions::Method::kLevenbergMarquardtSchur, train::FitOptions::Method::kVariableProjection};
const char* MethodName(train::FitOptions::Method method) {
  switch (method) {
    case train::FitOptions::Method::kLevenbergMarquardt: return "Ceres LM";
    case train::FitOptions::Method::kQuasiNewton: return "quasi-Newton";
    case train::FitOptions::Method::kLevenbergMarquardtSchur: return "Schur LM";
    case train::FitOptions::Method::kVariableProjection: return "variable projection";
  }
  return "?";
}

TEST(DominanceReach, EveryFittedClassStaysWithinTheBound) {
  auto rng = Rng(21);
  const double sigma = 1.0;
  const Synthetic local = MakeData(rng, sigma, Class3::kLikeTheOthers), flat = MakeData(rng, sigma, Class3::kFlat);
  EXPECT_LT(WorstReach(local.truth), 1.0);
  EXPECT_GT(WorstReach(flat.truth), 20.0);  // class 3 of these data reaches far
  for (const auto method : kMethods) {
    const bool lm = method != train::FitOptions::Method::kQuasiNewton;
    const char* name = MethodName(method);
    train::FitOptions options;
    options.method = method;
    options.max_iterations = lm ? 60 : 1500;
    options.patience = lm ? 10 : 50;
    for (const double reach : {1.0, 4.0}) {
      options.max_reach_s = reach;
      // Data the bound can represent: the fit reaches the noise floor.
      const train::ComponentFit fit = train::FitComponent(local.train, local.heldout, kClasses, options);
      const double heldout = train::Rmse(fit.parameters, local.heldout);
      EXPECT_LT(heldout, 1.05 * sigma) << name << ", R " << reach << ": " << fit.stop_reason;
      EXPECT_LE(WorstReach(fit.parameters), reach * (1 + 1e-9)) << name << ", R " << reach;
      // Data it cannot: the bound holds all the same, on every class.
      const train::ComponentFit pressed = train::FitComponent(flat.train, flat.heldout, kClasses, options);
      EXPECT_LE(WorstReach(pressed.parameters), reach * (1 + 1e-9)) << name << ", R " << reach << ": " << pressed.stop_reason;
      std::printf("%s, R %.1f s: held-out RMSE %.4f (noise %.1f), worst reach %.3f s / %.3f s with the flat class\n", name,
                  reach, heldout, sigma, WorstReach(fit.parameters), WorstReach(pressed.parameters));
    }
  }
  // An initial rate below the bound's minimum is refused by name.
  train::FitOptions bad;
  bad.max_reach_s = 1.0;
  bad.initial_rate = 5.0;
  try {
    bad.Check();
    ADD_FAILURE() << "initial_rate below the reach bound accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("initial_rate"), std::string::npos) << e.what();
  }
  bad.max_reach_s = 0.0;  // unbounded: any positive rate
  EXPECT_NO_THROW(bad.Check());
  bad.max_reach_s = -1.0;
  EXPECT_THROW(bad.Check(), OptionsError);
}

// The rates' upper bound (core::kMaxDominanceRate) and the magnitudes' bounds
// (core::kMaxDominanceMagnitude) are the model files' limits, so every fitted model can be saved
// and read back: without them these data drove the quasi-Newton fit's A of class 3 to 2·10¹³, and
// the paper-scale corpus drove θ to 7.5·10¹⁴.
TEST(DominanceReach, FittedRatesStayWithinTheModelFilesLimit) {
  auto rng = Rng(22);
  const Synthetic instant = MakeData(rng, 0.5, Class3::kInstant);
  for (const auto method : kMethods) {
    const bool lm = method != train::FitOptions::Method::kQuasiNewton;
    train::FitOptions options;
    options.method = method;
    options.max_iterations = lm ? 60 : 1500;
    options.patience = lm ? 10 : 50;
    const train::ComponentFit fit = train::FitComponent(instant.train, instant.heldout, kClasses, options);
    double highest = 0, largest = 0, smallest = std::numeric_limits<double>::infinity();
    for (const auto& d : fit.parameters.dominance) {
      highest = std::max({highest, d.theta, d.phi});
      largest = std::max(largest, d.magnitude);
      smallest = std::min(smallest, d.magnitude);
    }
    const auto& d3 = fit.parameters.dominance[3];
    std::printf("%s: highest fitted rate %.3g (class 3: a %.3g, theta %.3g, phi %.3g, alpha %.2f)\n", MethodName(method),
                highest, d3.magnitude, d3.theta, d3.phi, d3.alpha);
    EXPECT_LE(highest, core::kMaxDominanceRate * (1 + 1e-9)) << MethodName(method);
    EXPECT_LE(largest, core::kMaxDominanceMagnitude * (1 + 1e-9)) << MethodName(method);
    EXPECT_GE(smallest, (1 - 1e-9) / core::kMaxDominanceMagnitude) << MethodName(method);
    EXPECT_NO_THROW(fit.parameters.Check());
  }
}

// A two-minute utterance and a random model: the synthesis plan's values (cut-off
// kSynthesisLogWeight, float) against the exact unpruned evaluator, and the terms per frame.
struct PrunedResult {
  double worst = 0;
  double terms_per_time = 0;
};

PrunedResult Synthesise(const std::vector<core::Segment>& segments, const core::CohenMassaroParameters& model) {
  auto plan = train::UtterancePlan::Make(segments, Rows(segments, 60.0), 60.0);
  plan.negligible_log_weight = train::kSynthesisLogWeight;
  plan.single_precision = true;
  std::vector<std::array<double, train::kClassBlockSize>> blocks(plan.classes.size());
  std::vector<const double*> pointers;
  for (std::size_t b = 0; b < plan.classes.size(); ++b) {
    const auto v = static_cast<std::size_t>(plan.classes[b]);
    train::ToBlock(model.target[v], model.dominance[v], blocks[b].data());
    pointers.push_back(blocks[b].data());
  }
  const train::ValueRuns runs = train::ReachedRuns(plan, pointers.data());
  std::vector<double> z(plan.rows.size());
  train::EvaluateRuns(plan, pointers.data(), runs, z.data());
  const Eigen::VectorXd exact = core::EvaluateCohenMassaro(model, segments, plan.times_s);
  PrunedResult r;
  for (std::size_t k = 0; k < z.size(); ++k) r.worst = std::max(r.worst, std::abs(z[k] - exact[static_cast<Eigen::Index>(k)]));
  r.terms_per_time = static_cast<double>(runs.total) / static_cast<double>(z.size());
  return r;
}

// Dominance within the bound: rates log-uniform in [12, 300] s^−α, α anywhere in its box.
core::CohenMassaroParameters BoundedModel(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> target(-40, 40), log_a(-2.0, 1.0), log_rate(std::log(12.0), std::log(300.0)),
      alpha(core::kMinDominanceAlpha, core::kMaxDominanceAlpha);
  core::CohenMassaroParameters p;
  for (int v = 0; v < kClasses; ++v) {
    p.target.push_back(target(rng));
    p.dominance.push_back({std::exp(log_a(rng)), std::exp(log_rate(rng)), std::exp(log_rate(rng)), alpha(rng)});
  }
  return p;
}

TEST(DominanceReach, PrunedSynthesisMatchesTheExactEvaluatorAndBoundedReachKeepsItLocal) {
  auto rng = Rng(22);
  const auto minute = RandomSegments(rng, 600);  // ≈ 60 s
  const auto two_minutes = RandomSegments(rng, 1200);
  double worst_terms = 0;
  for (int trial = 0; trial < 6; ++trial) {
    core::CohenMassaroParameters model = BoundedModel(rng);
    if (trial >= 3) model.dominance[3] = {0.3, 12.0, 12.0, 0.5};  // the flattest the bound allows
    const PrunedResult short_run = Synthesise(minute, model), long_run = Synthesise(two_minutes, model);
    // Targets span ±40: the documented error is under 1e-3 of the spread, files round to 1 FAPU.
    EXPECT_LT(long_run.worst, 0.04) << "trial " << trial;
    // Terms per frame do not grow with the utterance: each segment reaches about a second.
    EXPECT_LT(long_run.terms_per_time, 1.3 * short_run.terms_per_time) << "trial " << trial;
    worst_terms = std::max(worst_terms, long_run.terms_per_time);
    std::printf("bounded trial %d: worst %.3g, terms per frame %.1f (1 min) %.1f (2 min)\n", trial, long_run.worst,
                short_run.terms_per_time, long_run.terms_per_time);
  }
  EXPECT_LT(worst_terms, 60.0);
  // A model from before the bound, with a class as flat as the paper-scale neutral model's
  // (θ = 0.047 s^−½): still exact within the same error, but every frame sums that class's every
  // segment, so the work grows with the length of the utterance.
  core::CohenMassaroParameters flat = BoundedModel(rng);
  flat.dominance[3] = {0.3, 0.047, 0.047, 0.5};
  const PrunedResult short_run = Synthesise(minute, flat), long_run = Synthesise(two_minutes, flat);
  EXPECT_LT(long_run.worst, 0.04);
  EXPECT_GT(long_run.terms_per_time, 1.6 * short_run.terms_per_time);
  std::printf("unbounded flat class: worst %.3g, terms per frame %.1f (1 min) %.1f (2 min)\n", long_run.worst,
              short_run.terms_per_time, long_run.terms_per_time);
}

}  // namespace
}  // namespace facecap::test

// The Cohen-Massaro cost and fit: analytic derivatives against ceres::GradientChecker, values
// against core's evaluator (the pruning stays within its documented tolerance), and fits on data
// generated from known parameters: recovery to the noise floor, early stopping at the held-out
// minimum, reproducibility, and clear errors.
#include <ceres/gradient_checker.h>

#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "training/coarticulation_fit.h"
#include "tests/test_support.h"
#include "tests/training/coarticulation_test_support.h"

namespace facecap::test {
namespace {

using core::Segment;
using train::kClassBlockSize;

TEST(CohenMassaroCost, AnalyticJacobianMatchesNumericalDifferentiation) {
  auto rng = Rng(1);
  const auto segments = RandomSegments(rng, 12);
  const auto plan = train::UtterancePlan::Make(segments, Rows(segments, 60.0), 60.0);
  const auto truth = TruthParameters(rng);
  std::vector<double> values(plan.rows.size(), 0.5);
  train::CohenMassaroUtteranceCost cost(&plan, values.data());
  std::vector<std::array<double, kClassBlockSize>> blocks(plan.classes.size());
  std::vector<double*> pointers;
  for (std::size_t b = 0; b < plan.classes.size(); ++b) {
    const int v = plan.classes[b];
    train::ToBlock(truth.target[static_cast<std::size_t>(v)], truth.dominance[static_cast<std::size_t>(v)], blocks[b].data());
    pointers.push_back(blocks[b].data());
  }
  ceres::NumericDiffOptions numeric;
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker checker(&cost, no_manifolds, numeric);
  // Pruned segments contribute exactly 0 where central differences see ~1e-27, which the
  // checker's relative test calls 100 % wrong; so compare against each block's scale instead.
  const auto worst_scaled_error = [&] {
    ceres::GradientChecker::ProbeResults results;
    checker.Probe(pointers.data(), 1e-6, &results);
    double worst = 0;
    for (std::size_t b = 0; b < results.jacobians.size(); ++b) {
      const double scale = std::max(1.0, results.numeric_jacobians[b].cwiseAbs().maxCoeff());
      worst = std::max(worst, (results.jacobians[b] - results.numeric_jacobians[b]).cwiseAbs().maxCoeff() / scale);
    }
    return worst;
  };
  EXPECT_LT(worst_scaled_error(), 1e-6);
  // Also away from α = 1 and with unequal rates, where the α- and rate-derivatives differ most.
  for (auto& b : blocks) {
    b[4] = 1.7;
    b[2] += 0.4;
  }
  EXPECT_LT(worst_scaled_error(), 1e-6);
  // A wrong derivative is caught: the same check on a cost whose α-derivative is dropped.
  class DropAlpha final : public ceres::CostFunction {
   public:
    explicit DropAlpha(const ceres::CostFunction* inner) : inner_(inner) {
      set_num_residuals(inner->num_residuals());
      *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
    }
    bool Evaluate(double const* const* p, double* r, double** j) const override {
      const bool ok = inner_->Evaluate(p, r, j);
      if (j)
        for (std::size_t b = 0; b < parameter_block_sizes().size(); ++b)
          if (j[b])
            for (int k = 0; k < num_residuals(); ++k) j[b][k * kClassBlockSize + 4] = 0.0;
      return ok;
    }

   private:
    const ceres::CostFunction* inner_;
  } broken(&cost);
  ceres::GradientChecker broken_checker(&broken, no_manifolds, numeric);
  ceres::GradientChecker::ProbeResults broken_results;
  broken_checker.Probe(pointers.data(), 1e-6, &broken_results);
  double broken_worst = 0;
  for (std::size_t b = 0; b < broken_results.jacobians.size(); ++b)
    broken_worst = std::max(broken_worst, (broken_results.jacobians[b] - broken_results.numeric_jacobians[b]).cwiseAbs().maxCoeff());
  EXPECT_GT(broken_worst, 1e-3);
}

TEST(CohenMassaroCost, ValuesMatchTheCoreEvaluatorWithinThePruningTolerance) {
  auto rng = Rng(2);
  for (int trial = 0; trial < 5; ++trial) {
    const auto segments = RandomSegments(rng, 40);
    const auto plan = train::UtterancePlan::Make(segments, Rows(segments, 100.0), 100.0);
    auto truth = TruthParameters(rng);
    if (trial == 4)  // slow decay with a small exponent: long reach, little pruning
      for (auto& d : truth.dominance) d = {d.magnitude, 3.0, 4.0, 0.5};
    std::vector<std::array<double, kClassBlockSize>> blocks(plan.classes.size());
    std::vector<const double*> pointers;
    for (std::size_t b = 0; b < plan.classes.size(); ++b) {
      const int v = plan.classes[b];
      train::ToBlock(truth.target[static_cast<std::size_t>(v)], truth.dominance[static_cast<std::size_t>(v)], blocks[b].data());
      pointers.push_back(blocks[b].data());
    }
    std::vector<double> z(plan.rows.size());
    train::EvaluatePlan(plan, pointers.data(), z.data(), nullptr);
    const Eigen::VectorXd exact = core::EvaluateCohenMassaro(truth, segments, plan.times_s);
    double worst = 0;
    for (std::size_t k = 0; k < z.size(); ++k) worst = std::max(worst, std::abs(z[k] - exact[static_cast<Eigen::Index>(k)]));
    EXPECT_LT(worst, 1e-8) << "trial " << trial;  // targets span ±40: 1e-9 of the spread
    // Synthesis settings: looser cut-off and float arithmetic, still far below a FAPU.
    auto synthesis_plan = plan;
    synthesis_plan.negligible_log_weight = train::kSynthesisLogWeight;
    synthesis_plan.single_precision = true;
    train::EvaluatePlan(synthesis_plan, pointers.data(), z.data(), nullptr);
    worst = 0;
    for (std::size_t k = 0; k < z.size(); ++k) worst = std::max(worst, std::abs(z[k] - exact[static_cast<Eigen::Index>(k)]));
    EXPECT_LT(worst, 1e-3) << "trial " << trial;
    EXPECT_GT(worst, 0.0) << "trial " << trial;  // it did take the float path
  }
}

using Synthetic = SyntheticUtterances;

// Utterances generated from known parameters plus Gaussian noise of `sigma`.
Synthetic MakeSynthetic(std::mt19937_64& rng, int train_count, int heldout_count, double sigma) {
  return MakeSyntheticUtterances(rng, train_count, heldout_count, sigma);
}

TEST(CohenMassaroFit, RecoversKnownParametersToTheNoiseFloor) {
  auto rng = Rng(3);
  const double sigma = 1.0;
  const Synthetic s = MakeSynthetic(rng, 30, 8, sigma);
  train::FitOptions options;
  options.max_iterations = 100;
  options.patience = 10;
  const train::ComponentFit fit = train::FitComponent(s.train, s.heldout, kClasses, options);
  const double heldout = train::Rmse(fit.parameters, s.heldout);
  EXPECT_LT(heldout, 1.05 * sigma) << fit.stop_reason;
  EXPECT_GT(heldout, 0.9 * sigma);  // it cannot beat the noise
  // The noise-free trajectories come back: error against the truth well under the noise.
  std::vector<train::FitData> clean;
  for (const auto& d : s.heldout) {
    const Eigen::VectorXd z = core::EvaluateCohenMassaro(s.truth, d.plan->segments, d.plan->times_s);
    clean.push_back({d.plan, std::vector<double>(z.data(), z.data() + z.size())});
  }
  EXPECT_LT(train::Rmse(fit.parameters, clean), 0.3 * sigma);
  for (int v = 1; v < kClasses; ++v)
    EXPECT_NEAR(fit.parameters.target[static_cast<std::size_t>(v)], s.truth.target[static_cast<std::size_t>(v)], 1.5)
        << "class " << v;
}

// The paper's classic approach (quasi-Newton on the gradient) minimises the same objective: given
// iterations enough it reaches the noise floor too, keeps α in its box, and needs many more
// iterations than Levenberg–Marquardt for it (the reason facecap uses LM; bench_training times both).
TEST(CohenMassaroFit, QuasiNewtonReachesTheSameFloorWithMoreIterations) {
  auto rng = Rng(3);
  const double sigma = 1.0;
  const Synthetic s = MakeSynthetic(rng, 30, 8, sigma);
  train::FitOptions lm;
  lm.max_iterations = 100;
  lm.patience = 10;
  train::FitOptions qn = lm;
  qn.method = train::FitOptions::Method::kQuasiNewton;
  qn.max_iterations = 2000;
  qn.patience = 50;
  const train::ComponentFit by_lm = train::FitComponent(s.train, s.heldout, kClasses, lm);
  const train::ComponentFit by_qn = train::FitComponent(s.train, s.heldout, kClasses, qn);
  const double heldout_lm = train::Rmse(by_lm.parameters, s.heldout), heldout_qn = train::Rmse(by_qn.parameters, s.heldout);
  EXPECT_LT(heldout_qn, 1.05 * sigma) << by_qn.stop_reason;
  EXPECT_NEAR(heldout_qn, heldout_lm, 0.03 * sigma);
  for (const auto& d : by_qn.parameters.dominance) {
    EXPECT_GE(d.alpha, core::kMinDominanceAlpha);
    EXPECT_LE(d.alpha, core::kMaxDominanceAlpha);
  }
  EXPECT_GT(by_qn.best_iteration, 3 * by_lm.best_iteration) << by_qn.stop_reason << " / " << by_lm.stop_reason;
  std::printf("held-out RMSE: LM %.4f at iteration %d, quasi-Newton %.4f at iteration %d\n", heldout_lm,
              by_lm.best_iteration, heldout_qn, by_qn.best_iteration);
}

// Variable projection's factors: the Jacobian at any targets is column 0 and (T_v − z) times the
// dominance columns, exactly as EvaluatePlan writes it.
TEST(CohenMassaroCost, JacobianFactorsTimesTargetOffsetAreTheJacobian) {
  auto rng = Rng(7);
  const auto segments = RandomSegments(rng, 12);
  const auto plan = train::UtterancePlan::Make(segments, Rows(segments, 60.0), 60.0);
  const auto truth = TruthParameters(rng);
  std::vector<std::array<double, kClassBlockSize>> blocks(plan.classes.size());
  std::vector<const double*> pointers;
  for (std::size_t b = 0; b < plan.classes.size(); ++b) {
    const int v = plan.classes[b];
    train::ToBlock(truth.target[static_cast<std::size_t>(v)], truth.dominance[static_cast<std::size_t>(v)], blocks[b].data());
    blocks[b][4] = 0.7 + 0.2 * static_cast<double>(b);
    pointers.push_back(blocks[b].data());
  }
  const std::size_t times = plan.rows.size();
  std::vector<std::vector<double>> jac(plan.classes.size(), std::vector<double>(times * kClassBlockSize));
  auto factors = jac;
  std::vector<double*> jac_ptr, factor_ptr;
  for (std::size_t b = 0; b < jac.size(); ++b) {
    jac_ptr.push_back(jac[b].data());
    factor_ptr.push_back(factors[b].data());
  }
  std::vector<double> z(times), unused(times);
  train::EvaluatePlan(plan, pointers.data(), z.data(), jac_ptr.data());
  train::EvaluateJacobianFactors(plan, pointers.data(), unused.data(), factor_ptr.data());
  double worst = 0.0, largest = 0.0;
  for (std::size_t b = 0; b < jac.size(); ++b)
    for (std::size_t k = 0; k < times; ++k)
      for (int j = 0; j < kClassBlockSize; ++j) {
        const double f = factors[b][k * kClassBlockSize + static_cast<std::size_t>(j)];
        const double expected = j == 0 ? f : (blocks[b][0] - z[k]) * f;
        const double actual = jac[b][k * kClassBlockSize + static_cast<std::size_t>(j)];
        worst = std::max(worst, std::abs(actual - expected));
        largest = std::max(largest, std::abs(actual));
      }
  EXPECT_GT(largest, 1.0);  // the comparison is not between zeros
  EXPECT_LT(worst, 1e-12 * largest);
}

// Variable projection and the Schur-eliminated Levenberg–Marquardt minimise the same objective:
// both reach Ceres LM's noise floor, keep every bound, and keep their held-out minimum.
TEST(CohenMassaroFit, VariableProjectionAndSchurReachTheSameFloor) {
  auto rng = Rng(3);
  const double sigma = 1.0;
  const Synthetic s = MakeSynthetic(rng, 30, 8, sigma);
  train::FitOptions lm;
  lm.max_iterations = 100;
  lm.patience = 10;
  const train::ComponentFit by_lm = train::FitComponent(s.train, s.heldout, kClasses, lm);
  const double heldout_lm = train::Rmse(by_lm.parameters, s.heldout);
  for (const auto method : {train::FitOptions::Method::kVariableProjection, train::FitOptions::Method::kLevenbergMarquardtSchur}) {
    train::FitOptions options = lm;
    options.method = method;
    const train::ComponentFit fit = train::FitComponent(s.train, s.heldout, kClasses, options);
    const double heldout = train::Rmse(fit.parameters, s.heldout);
    EXPECT_LT(heldout, 1.05 * sigma) << fit.stop_reason;
    EXPECT_NEAR(heldout, heldout_lm, 0.01 * sigma);
    for (int v = 1; v < kClasses; ++v)
      EXPECT_NEAR(fit.parameters.target[static_cast<std::size_t>(v)], s.truth.target[static_cast<std::size_t>(v)], 1.5)
          << "class " << v;
    const double min_rate = std::exp(train::MinimumLogRate(options.max_reach_s));
    for (const auto& d : fit.parameters.dominance) {
      EXPECT_GE(d.alpha, core::kMinDominanceAlpha);
      EXPECT_LE(d.alpha, core::kMaxDominanceAlpha);
      EXPECT_GE(d.theta, min_rate * (1 - 1e-12));
      EXPECT_GE(d.phi, min_rate * (1 - 1e-12));
    }
    auto best = fit.curve.front();
    for (const auto& r : fit.curve)
      if (r.heldout_rmse < best.heldout_rmse) best = r;
    EXPECT_EQ(fit.best_iteration, best.iteration);
    EXPECT_NEAR(heldout, best.heldout_rmse, 1e-9 * best.heldout_rmse);
    EXPECT_LE(fit.curve.back().train_rmse, fit.curve.front().train_rmse);
    std::printf("held-out RMSE: Ceres LM %.4f at iteration %d of %d, %s %.4f at iteration %d of %d (%s)\n", heldout_lm,
                by_lm.best_iteration, by_lm.iterations,
                method == train::FitOptions::Method::kVariableProjection ? "variable projection" : "Schur LM", heldout,
                fit.best_iteration, fit.iterations, fit.stop_reason.c_str());
  }
}

TEST(CohenMassaroFit, EarlyStoppingKeepsTheHeldOutMinimum) {
  auto rng = Rng(4);
  // Few training utterances and much noise: the training error keeps falling after the
  // held-out error has turned.
  const Synthetic s = MakeSynthetic(rng, 3, 6, 8.0);
  train::FitOptions options;
  options.max_iterations = 80;
  options.patience = 4;
  options.prior_weight = 0.0;
  const train::ComponentFit fit = train::FitComponent(s.train, s.heldout, kClasses, options);
  ASSERT_GE(fit.curve.size(), 2u);
  auto best = fit.curve.front();
  for (const auto& r : fit.curve)
    if (r.heldout_rmse < best.heldout_rmse) best = r;
  EXPECT_EQ(fit.best_iteration, best.iteration);
  EXPECT_NEAR(train::Rmse(fit.parameters, s.heldout), best.heldout_rmse, 1e-9 * best.heldout_rmse);
  if (fit.stop_reason.rfind("early stopping", 0) == 0) {
    EXPECT_EQ(fit.curve.back().iteration >= fit.best_iteration, true);
    int after = 0;
    for (const auto& r : fit.curve) after += r.iteration > fit.best_iteration ? 1 : 0;
    EXPECT_EQ(after, options.patience);
  }
  EXPECT_LE(fit.curve.back().train_rmse, fit.curve.front().train_rmse);
}

TEST(CohenMassaroFit, IsReproducibleAndRecordsUnseenClasses) {
  auto rng = Rng(5);
  Synthetic s = MakeSynthetic(rng, 6, 2, 1.0);
  train::FitOptions options;
  options.max_iterations = 15;
  const auto a = train::FitComponent(s.train, s.heldout, kClasses + 1, options);
  const auto b = train::FitComponent(s.train, s.heldout, kClasses + 1, options);
  EXPECT_EQ(a.parameters.target, b.parameters.target);
  ASSERT_EQ(a.curve.size(), b.curve.size());
  for (std::size_t i = 0; i < a.curve.size(); ++i) EXPECT_EQ(a.curve[i].heldout_rmse, b.curve[i].heldout_rmse);
  // Class kClasses occurs nowhere: no frames, initial dominance, finite target.
  EXPECT_EQ(a.frames_per_class.back(), 0);
  EXPECT_FALSE(a.Fitted(kClasses));
  EXPECT_TRUE(std::isfinite(a.parameters.target.back()));
  EXPECT_NO_THROW(a.parameters.Check());
}

TEST(CohenMassaroFit, BadInputIsRejected) {
  auto rng = Rng(6);
  Synthetic s = MakeSynthetic(rng, 2, 1, 1.0);
  train::FitOptions options;
  EXPECT_THROW(train::FitComponent({}, s.heldout, kClasses, options), Error);
  EXPECT_THROW(train::FitComponent(s.train, {}, kClasses, options), Error);
  EXPECT_THROW(train::FitComponent(s.train, s.heldout, 3, options), Error);  // classes outside the table
  options.patience = 0;
  try {
    train::FitComponent(s.train, s.heldout, kClasses, options);
    ADD_FAILURE() << "patience 0 accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("patience"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace facecap::test

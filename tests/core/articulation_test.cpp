// Articulation forward models: Cohen–Massaro dominance blending and critically damped
// second-order target dynamics.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/articulation/cohen_massaro.h"
#include "core/articulation/second_order.h"
#include "core/error.h"
#include "tests/test_support.h"

namespace facecap::core {
namespace {

// A minimal forward-mode dual number: enough to check that the templated evaluators differentiate
// like a Ceres Jet would (same operator set: arithmetic, exp, log, comparison on the value).
struct Dual {
  double a = 0.0;  // value
  double d = 0.0;  // derivative
  Dual() = default;
  explicit Dual(double value, double derivative = 0.0) : a(value), d(derivative) {}
};
Dual operator+(Dual x, Dual y) { return Dual(x.a + y.a, x.d + y.d); }
Dual operator-(Dual x, Dual y) { return Dual(x.a - y.a, x.d - y.d); }
Dual operator-(Dual x) { return Dual(-x.a, -x.d); }
Dual operator*(Dual x, Dual y) { return Dual(x.a * y.a, x.d * y.a + x.a * y.d); }
Dual operator*(Dual x, double y) { return Dual(x.a * y, x.d * y); }
Dual operator/(Dual x, Dual y) { return Dual(x.a / y.a, (x.d * y.a - x.a * y.d) / (y.a * y.a)); }
bool operator<(Dual x, Dual y) { return x.a < y.a; }
bool operator>(Dual x, Dual y) { return x.a > y.a; }
Dual exp(Dual x) { return Dual(std::exp(x.a), std::exp(x.a) * x.d); }
Dual log(Dual x) { return Dual(std::log(x.a), x.d / x.a); }

CohenMassaroParameters TwoClasses(double target0, double target1, DominanceParameters d0, DominanceParameters d1) {
  CohenMassaroParameters parameters;
  parameters.target = {target0, target1};
  parameters.dominance = {d0, d1};
  return parameters;
}

std::vector<double> Times(double from, double to, int count) {
  std::vector<double> times;
  for (int k = 0; k < count; ++k) times.push_back(from + (to - from) * k / (count - 1));
  return times;
}

TEST(CohenMassaro, OneSegmentGivesItsTargetEverywhere) {
  CohenMassaroParameters parameters;
  parameters.target = {3.5};
  parameters.dominance = {{1.0, 12.0, 8.0, 1.0}};
  const std::vector<Segment> segments{{0.2, 0.4, 0}};
  const std::vector<double> times{-100.0, 0.0, 0.3, 0.35, 1.0, 1e4};
  const Eigen::VectorXd z = EvaluateCohenMassaro(parameters, segments, times);
  for (Eigen::Index k = 0; k < z.size(); ++k) EXPECT_DOUBLE_EQ(z[k], 3.5) << times[static_cast<std::size_t>(k)];
}

TEST(CohenMassaro, EqualDominancesCrossAtTheMidpointOfTheCentres) {
  const DominanceParameters d{1.0, 15.0, 15.0, 1.0};
  const auto parameters = TwoClasses(-2.0, 4.0, d, d);
  const std::vector<Segment> segments{{0.0, 0.2, 0}, {0.2, 0.6, 1}};  // centres 0.1 and 0.4
  const double midpoint = 0.25;
  const std::vector<double> at{midpoint};
  EXPECT_NEAR(EvaluateCohenMassaro(parameters, segments, at)[0], 1.0, 1e-12);
  const Eigen::MatrixXd w = CohenMassaroWeights(parameters, segments, at);
  EXPECT_NEAR(w(0, 0), 0.5, 1e-12);
  EXPECT_NEAR(w(0, 1), 0.5, 1e-12);
  // Before the midpoint the first segment dominates, after it the second.
  const std::vector<double> around{midpoint - 0.01, midpoint + 0.01};
  const Eigen::MatrixXd w2 = CohenMassaroWeights(parameters, segments, around);
  EXPECT_GT(w2(0, 0), 0.5);
  EXPECT_LT(w2(1, 0), 0.5);
}

TEST(CohenMassaro, SymmetricParametersGiveSymmetricCurves) {
  const DominanceParameters d{1.3, 20.0, 20.0, 1.4};
  const auto parameters = TwoClasses(0.0, 1.0, d, d);
  const std::vector<Segment> segments{{0.0, 0.2, 0}, {0.3, 0.5, 1}};  // centres 0.1, 0.4; mid 0.25
  for (double s : {0.0, 0.02, 0.1, 0.15, 0.3, 1.0}) {
    const std::vector<double> pair{0.25 - s, 0.25 + s};
    const Eigen::VectorXd z = EvaluateCohenMassaro(parameters, segments, pair);
    EXPECT_NEAR(z[0] + z[1], 1.0, 1e-12) << s;
  }
  // Weights sum to one and z = W · target.
  auto rng = test::Rng(3);
  std::uniform_real_distribution<double> uniform(-1.0, 2.0);
  std::vector<double> times;
  for (int k = 0; k < 50; ++k) times.push_back(uniform(rng));
  const Eigen::MatrixXd w = CohenMassaroWeights(parameters, segments, times);
  const Eigen::VectorXd z = EvaluateCohenMassaro(parameters, segments, times);
  const Eigen::Vector2d target(0.0, 1.0);
  EXPECT_LT((w.rowwise().sum() - Eigen::VectorXd::Ones(50)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((w * target - z).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(CohenMassaro, FarFromAllSegmentsStaysDefined) {
  // Every dominance underflows to 0 in double at these distances; z must still be finite.
  const auto parameters = TwoClasses(1.0, 5.0, {1.0, 50.0, 50.0, 2.0}, {1.0, 50.0, 80.0, 2.0});
  const std::vector<Segment> segments{{0.0, 0.1, 0}, {0.1, 0.2, 1}};
  const std::vector<double> times{-1e4, -50.0, 30.0, 1e4};
  const Eigen::VectorXd z = EvaluateCohenMassaro(parameters, segments, times);
  ASSERT_TRUE(z.allFinite());
  for (Eigen::Index k = 0; k < z.size(); ++k) {
    EXPECT_GE(z[k], 1.0);
    EXPECT_LE(z[k], 5.0);
  }
  // Long after both segments the one with the slower carry-over (class 0, φ = 50) wins.
  EXPECT_DOUBLE_EQ(z[3], 1.0);
  // Long before, with equal θ, the nearer segment (class 0, centre 0.05 s) wins.
  EXPECT_DOUBLE_EQ(z[0], 1.0);
}

TEST(CohenMassaro, DerivativeWithRespectToATargetIsTheNormalisedDominance) {
  const CohenMassaroParameters parameters{{0.5, -1.0, 2.0},
                                          {{1.0, 10.0, 14.0, 1.0}, {2.0, 25.0, 12.0, 1.5}, {0.7, 8.0, 9.0, 0.8}}};
  const std::vector<Segment> segments{{0.0, 0.15, 2}, {0.15, 0.25, 0}, {0.25, 0.4, 1}, {0.4, 0.5, 0}, {0.5, 0.9, 2}};
  const std::vector<double> times = Times(-0.2, 1.1, 27);
  const Eigen::MatrixXd w = CohenMassaroWeights(parameters, segments, times);
  std::vector<DominanceParametersT<Dual>> dominance;
  for (const auto& d : parameters.dominance)
    dominance.push_back({Dual(d.magnitude), Dual(d.theta), Dual(d.phi), Dual(d.alpha)});
  for (int v = 0; v < 3; ++v) {
    std::vector<Dual> targets;
    for (int u = 0; u < 3; ++u) targets.push_back(Dual(parameters.target[static_cast<std::size_t>(u)], u == v ? 1.0 : 0.0));
    for (std::size_t k = 0; k < times.size(); ++k) {
      const Dual z = CohenMassaroValue<Dual>(segments, times[k], std::span<const Dual>(targets),
                                             std::span<const DominanceParametersT<Dual>>(dominance));
      EXPECT_NEAR(z.d, w(static_cast<Eigen::Index>(k), v), 1e-12) << "class " << v << " t " << times[k];
    }
  }
}

TEST(CohenMassaro, DominanceDerivativesMatchFiniteDifferences) {
  const CohenMassaroParameters parameters{{0.5, -1.0}, {{1.0, 10.0, 14.0, 1.0}, {2.0, 25.0, 12.0, 1.5}}};
  const std::vector<Segment> segments{{0.0, 0.2, 0}, {0.2, 0.3, 1}, {0.3, 0.6, 0}};
  const std::vector<Dual> targets{Dual(0.5), Dual(-1.0)};
  // Include the segment centres (d = 0), where the α-derivative must stay finite.
  for (double t : {-0.1, 0.1, 0.2, 0.25, 0.33, 0.45, 0.8}) {
    for (int field = 0; field < 4; ++field) {
      std::vector<DominanceParametersT<Dual>> dominance;
      for (const auto& d : parameters.dominance)
        dominance.push_back({Dual(d.magnitude), Dual(d.theta), Dual(d.phi), Dual(d.alpha)});
      Dual* seeded[] = {&dominance[1].magnitude, &dominance[1].theta, &dominance[1].phi, &dominance[1].alpha};
      seeded[field]->d = 1.0;
      const Dual z = CohenMassaroValue<Dual>(segments, t, std::span<const Dual>(targets),
                                             std::span<const DominanceParametersT<Dual>>(dominance));
      const double h = 1e-6;
      auto at = [&](double delta) {
        CohenMassaroParameters p = parameters;
        double* fields[] = {&p.dominance[1].magnitude, &p.dominance[1].theta, &p.dominance[1].phi,
                            &p.dominance[1].alpha};
        *fields[field] += delta;
        return EvaluateCohenMassaro(p, segments, std::vector<double>{t})[0];
      };
      ASSERT_TRUE(std::isfinite(z.d)) << "field " << field << " t " << t;
      EXPECT_NEAR(z.d, (at(h) - at(-h)) / (2 * h), 1e-6) << "field " << field << " t " << t;
    }
  }
}

TEST(CohenMassaro, ChecksNameTheBadField) {
  auto message = [](const CohenMassaroParameters& p) -> std::string {
    try {
      p.Check();
    } catch (const OptionsError& error) {
      return error.what();
    }
    return "no error";
  };
  const DominanceParameters ok{1.0, 10.0, 10.0, 1.0};
  EXPECT_EQ(message(TwoClasses(0, 1, ok, ok)), "no error");
  EXPECT_NE(message(TwoClasses(0, 1, ok, {0.0, 10, 10, 1})).find("dominance[1].magnitude = 0"), std::string::npos);
  EXPECT_NE(message(TwoClasses(0, 1, {1, -2, 10, 1}, ok)).find("dominance[0].theta = -2"), std::string::npos);
  EXPECT_NE(message(TwoClasses(0, 1, ok, {1, 10, 0, 1})).find("dominance[1].phi"), std::string::npos);
  EXPECT_NE(message(TwoClasses(0, 1, ok, {1, 10, 10, 4.5})).find("dominance[1].alpha = 4.5 must be in [0.5, 4]"),
            std::string::npos);
  EXPECT_NE(message(TwoClasses(0, 1, ok, {1, 10, 10, 0.4})).find("alpha"), std::string::npos);
  EXPECT_NE(message(TwoClasses(std::nan(""), 1, ok, ok)).find("target[0]"), std::string::npos);
  CohenMassaroParameters mismatched = TwoClasses(0, 1, ok, ok);
  mismatched.dominance.pop_back();
  EXPECT_NE(message(mismatched).find("dominance.size()"), std::string::npos);
  EXPECT_NE(message(CohenMassaroParameters{}).find("target.size()"), std::string::npos);

  const auto parameters = TwoClasses(0, 1, ok, ok);
  const std::vector<double> times{0.0};
  EXPECT_THROW(EvaluateCohenMassaro(parameters, {}, times), Error);
  const std::vector<Segment> out_of_range{{0.0, 0.1, 2}};
  EXPECT_THROW(EvaluateCohenMassaro(parameters, out_of_range, times), Error);
  const std::vector<Segment> reversed{{0.2, 0.1, 0}};
  EXPECT_THROW(EvaluateCohenMassaro(parameters, reversed, times), Error);
  const std::vector<Segment> fine{{0.0, 0.1, 0}};
  EXPECT_THROW(EvaluateCohenMassaro(parameters, fine, std::vector<double>{std::nan("")}), Error);
}

double StepResponse(double t, double tau) { return 1.0 - (1.0 + t / tau) * std::exp(-t / tau); }

TEST(SecondOrder, StepResponseIsTheAnalyticCriticallyDampedCurve) {
  const double rate = 60.0;
  for (double tau : {0.01, 0.04, 0.25}) {
    const std::vector<double> targets(300, 1.0);
    const std::vector<double> x = CriticallyDampedResponse(targets, rate, tau, 0.0);
    ASSERT_EQ(x.size(), targets.size());
    for (std::size_t k = 0; k < x.size(); ++k) EXPECT_NEAR(x[k], StepResponse(k / rate, tau), 1e-9) << tau << " " << k;
    // No overshoot, monotone.
    for (std::size_t k = 1; k < x.size(); ++k) {
      EXPECT_LE(x[k], 1.0);
      EXPECT_GE(x[k], x[k - 1]);
    }
  }
  // Scaled and shifted: from x0 toward u the same curve.
  const std::vector<double> targets(50, -3.0);
  const std::vector<double> x = CriticallyDampedResponse(targets, 100.0, 0.05, 2.0);
  for (std::size_t k = 0; k < x.size(); ++k) EXPECT_NEAR(x[k], 2.0 - 5.0 * StepResponse(k / 100.0, 0.05), 1e-9);
}

TEST(SecondOrder, ExactDiscretisationDoesNotDependOnTheRate) {
  // A held piecewise-constant input sampled at 60 Hz and at 240 Hz agrees at the common times.
  auto rng = test::Rng(4);
  std::uniform_real_distribution<double> level(-5.0, 5.0);
  std::vector<double> slow, fast;
  for (int k = 0; k < 120; ++k) {
    const double u = level(rng);
    slow.push_back(u);
    for (int j = 0; j < 4; ++j) fast.push_back(u);
  }
  const auto x_slow = CriticallyDampedResponse(slow, 60.0, 0.03, 0.5);
  const auto x_fast = CriticallyDampedResponse(fast, 240.0, 0.03, 0.5);
  for (std::size_t k = 0; k < x_slow.size(); ++k) EXPECT_NEAR(x_slow[k], x_fast[4 * k], 1e-9) << k;
}

TEST(SecondOrder, RestStaysAndFastArticulatorsFollowTheTarget) {
  const std::vector<double> constant(100, 1.7);
  for (double value : CriticallyDampedResponse(constant, 60.0, 0.1, 1.7)) EXPECT_NEAR(value, 1.7, 1e-12);

  const std::vector<double> targets{0.0, 1.0, 1.0, -2.0, 4.0, 4.0, 0.5};
  for (double tau : {1e-6, 1e-300}) {
    const auto x = CriticallyDampedResponse(targets, 60.0, tau, 0.0);
    EXPECT_EQ(x[0], 0.0);
    for (std::size_t k = 1; k < x.size(); ++k) EXPECT_NEAR(x[k], targets[k - 1], 1e-9) << tau << " " << k;
  }
  EXPECT_TRUE(CriticallyDampedResponse({}, 60.0, 0.1, 0.0).empty());
}

TEST(SecondOrder, TemplateDifferentiatesWithRespectToTheTimeConstant) {
  const std::vector<double> levels{0.0, 1.0, 1.0, 1.0, -1.0, -1.0, 2.0, 2.0, 2.0, 0.0};
  std::vector<Dual> targets;
  for (double u : levels) targets.push_back(Dual(u));
  std::vector<Dual> out(levels.size());
  const double tau = 0.05;
  CriticallyDampedResponseT<Dual>(targets.data(), targets.size(), 60.0, Dual(tau, 1.0), Dual(0.3), out.data());
  const double h = 1e-7;
  const auto plus = CriticallyDampedResponse(levels, 60.0, tau + h, 0.3);
  const auto minus = CriticallyDampedResponse(levels, 60.0, tau - h, 0.3);
  for (std::size_t k = 0; k < levels.size(); ++k) EXPECT_NEAR(out[k].d, (plus[k] - minus[k]) / (2 * h), 1e-5) << k;
}

TEST(SecondOrder, ChecksNameTheBadArgument) {
  const std::vector<double> targets{1.0};
  auto message = [&](double rate, double tau, double x0) -> std::string {
    try {
      CriticallyDampedResponse(targets, rate, tau, x0);
    } catch (const OptionsError& error) {
      return error.what();
    }
    return "no error";
  };
  EXPECT_NE(message(60.0, 0.0, 0.0).find("time_constant_s = 0"), std::string::npos);
  EXPECT_NE(message(-1.0, 0.1, 0.0).find("rate_hz = -1"), std::string::npos);
  EXPECT_NE(message(60.0, 0.1, std::nan("")).find("x0"), std::string::npos);
  EXPECT_THROW(CriticallyDampedResponse(std::vector<double>{1.0, std::nan("")}, 60.0, 0.1, 0.0), Error);
}

}  // namespace
}  // namespace facecap::core

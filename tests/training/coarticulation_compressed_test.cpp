// The compressed residual block of Ceres' Levenberg–Marquardt (training/coarticulation_compressed.h):
// against one residual block per utterance it has the same cost, gradient, Gauss–Newton matrix,
// column norms and model cost of any step, evaluates each point once, and the fit through it
// takes the same iterations to the same model.
#include <random>

#include <gtest/gtest.h>

#include "training/coarticulation_compressed.h"
#include "tests/test_support.h"
#include "tests/training/coarticulation_test_support.h"

namespace facecap::test {
namespace {

using train::kClassBlockSize;

using Utterances = SyntheticUtterances;

Utterances MakeUtterances(std::mt19937_64& rng, int train_count, int heldout_count, double sigma) {
  return MakeSyntheticUtterances(rng, train_count, heldout_count, sigma);
}

// Residuals and Jacobian (dense, columns 5 per class of `live`) of one block per utterance.
void PerUtterance(const std::vector<train::FitData>& data, const std::vector<std::array<double, kClassBlockSize>>& blocks,
                  Eigen::VectorXd& r, Eigen::MatrixXd& jacobian) {
  Eigen::Index rows = 0;
  for (const auto& d : data) rows += static_cast<Eigen::Index>(d.values.size());
  const auto n = static_cast<Eigen::Index>(kClassBlockSize * blocks.size());
  r.setZero(rows);
  jacobian.setZero(rows, n);
  Eigen::Index row = 0;
  for (const auto& d : data) {
    train::CohenMassaroUtteranceCost cost(d.plan, d.values.data());
    const auto times = static_cast<Eigen::Index>(d.values.size());
    std::vector<const double*> parameters;
    std::vector<std::vector<double>> jac(d.plan->classes.size(), std::vector<double>(static_cast<std::size_t>(times * kClassBlockSize)));
    std::vector<double*> jac_pointers;
    for (std::size_t b = 0; b < d.plan->classes.size(); ++b) {
      parameters.push_back(blocks[static_cast<std::size_t>(d.plan->classes[b])].data());
      jac_pointers.push_back(jac[b].data());
    }
    ASSERT_TRUE(cost.Evaluate(parameters.data(), r.data() + row, jac_pointers.data()));
    for (std::size_t b = 0; b < d.plan->classes.size(); ++b)
      for (Eigen::Index k = 0; k < times; ++k)
        for (int j = 0; j < kClassBlockSize; ++j)
          jacobian(row + k, kClassBlockSize * d.plan->classes[b] + j) = jac[b][static_cast<std::size_t>(k * kClassBlockSize + j)];
    row += times;
  }
}

// The compressed block's residuals and Jacobian, dense.
bool Compressed(const train::CompressedUtterancesCost& cost, const std::vector<std::array<double, kClassBlockSize>>& blocks,
                Eigen::VectorXd& f, Eigen::MatrixXd* jacobian) {
  const auto n = static_cast<Eigen::Index>(kClassBlockSize * blocks.size());
  f.setZero(n + 1);
  std::vector<const double*> parameters;
  for (const auto& b : blocks) parameters.push_back(b.data());
  std::vector<std::vector<double>> jac(blocks.size(), std::vector<double>(static_cast<std::size_t>((n + 1) * kClassBlockSize)));
  std::vector<double*> jac_pointers;
  for (auto& j : jac) jac_pointers.push_back(j.data());
  if (!cost.Evaluate(parameters.data(), f.data(), jacobian ? jac_pointers.data() : nullptr)) return false;
  if (!jacobian) return true;
  jacobian->setZero(n + 1, n);
  for (std::size_t c = 0; c < blocks.size(); ++c)
    for (Eigen::Index i = 0; i <= n; ++i)
      for (int j = 0; j < kClassBlockSize; ++j)
        (*jacobian)(i, kClassBlockSize * static_cast<Eigen::Index>(c) + j) = jac[c][static_cast<std::size_t>(i * kClassBlockSize + j)];
  return true;
}

double RelativeError(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected) {
  return (actual - expected).cwiseAbs().maxCoeff() / std::max(1e-300, expected.cwiseAbs().maxCoeff());
}

TEST(CompressedUtterances, KeepTheCostGradientNormalMatrixAndModelCostOfEveryStep) {
  auto rng = Rng(11);
  const Utterances s = MakeUtterances(rng, 12, 0, 1.0);
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<std::array<double, kClassBlockSize>> blocks(kClasses);
    std::normal_distribution<double> jitter(0.0, 0.3);
    for (int v = 0; v < kClasses; ++v) {
      train::ToBlock(s.truth.target[static_cast<std::size_t>(v)] + 5 * jitter(rng), s.truth.dominance[static_cast<std::size_t>(v)],
                     blocks[static_cast<std::size_t>(v)].data());
      for (int j = 1; j < kClassBlockSize; ++j) blocks[static_cast<std::size_t>(v)][static_cast<std::size_t>(j)] += jitter(rng);
    }
    // Trial 2: a class out-dominated everywhere by e^−40, so its five columns are zero to
    // rounding and JᵀJ is singular.
    if (trial == 2) blocks[3][1] = -40.0;
    std::vector<int> live(kClasses);
    for (int v = 0; v < kClasses; ++v) live[static_cast<std::size_t>(v)] = v;
    const train::CompressedUtterancesCost cost(s.train, live);
    Eigen::VectorXd r, f;
    Eigen::MatrixXd j, jc;
    PerUtterance(s.train, blocks, r, j);
    ASSERT_TRUE(Compressed(cost, blocks, f, &jc));
    if (trial == 2) {
      EXPECT_LT(j.middleCols(kClassBlockSize * 3, kClassBlockSize).cwiseAbs().maxCoeff(), 1e-12);
    }
    EXPECT_NEAR(f.squaredNorm(), r.squaredNorm(), 1e-10 * r.squaredNorm()) << "trial " << trial;
    EXPECT_LT(RelativeError(jc.transpose() * f, j.transpose() * r), 1e-9) << "trial " << trial;
    EXPECT_LT(RelativeError(jc.transpose() * jc, j.transpose() * j), 1e-11) << "trial " << trial;
    EXPECT_LT(RelativeError(jc.colwise().norm(), j.colwise().norm()), 1e-11) << "trial " << trial;
    EXPECT_EQ(jc.row(jc.rows() - 1).cwiseAbs().maxCoeff(), 0.0);  // ρ has no derivative
    for (int step = 0; step < 3; ++step) {
      const Eigen::VectorXd delta = Eigen::VectorXd::Random(jc.cols()) * std::pow(10.0, -step);
      const double expected = (r + j * delta).squaredNorm();
      EXPECT_NEAR((f + jc * delta).squaredNorm(), expected, 1e-9 * expected) << "trial " << trial << " step " << step;
    }
    // The same point again is answered from the last evaluation, values only or not.
    const auto before = cost.counts();
    Eigen::VectorXd again;
    ASSERT_TRUE(Compressed(cost, blocks, again, nullptr));
    EXPECT_EQ(again, f);
    EXPECT_EQ(cost.counts().reused, before.reused + 1);
    EXPECT_EQ(cost.counts().jacobian_evaluations, before.jacobian_evaluations);
    // A cost-only request at a new point evaluates values only: [0; ‖r‖].
    blocks[1][0] += 1.0;
    PerUtterance(s.train, blocks, r, j);
    ASSERT_TRUE(Compressed(cost, blocks, f, nullptr));
    EXPECT_EQ(cost.counts().value_evaluations, before.value_evaluations + 1);
    EXPECT_EQ(f.head(f.size() - 1).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_NEAR(f.squaredNorm(), r.squaredNorm(), 1e-10 * r.squaredNorm());
  }
}

// The AVX2 tiles and the portable rank update give the lower triangle of JᵀJ, with columns that
// are zero on leading, trailing or all rows (as pruning leaves them) and widths off the tiles.
TEST(CompressedUtterances, NormalMatrixKernelsAgree) {
  auto rng = Rng(14);
  std::uniform_real_distribution<double> value(-2.0, 2.0);
  for (const std::int64_t width : {5, 20, 45, 90, 93}) {
    const std::int64_t rows = 37 + width, stride = (width + 7) / 8 * 8;
    std::vector<double> j(static_cast<std::size_t>(rows * stride), 0.0);
    std::uniform_int_distribution<std::int64_t> row(0, rows - 1);
    for (std::int64_t c = 0; c < width; ++c) {
      std::int64_t lo = row(rng), hi = row(rng);
      if (lo > hi) std::swap(lo, hi);
      if (c % 7 == 3) hi = lo;  // an all-zero column
      for (std::int64_t k = lo; k < hi; ++k) j[static_cast<std::size_t>(k * stride + c)] = value(rng);
    }
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jm(j.data(), rows, stride);
    const Eigen::MatrixXd expected = (jm.leftCols(width).transpose() * jm.leftCols(width)).eval();
    for (const auto kernel : {train::ValuesKernel::kAuto, train::ValuesKernel::kPortable}) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> out =
          Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(width, width);
      train::NormalMatrixLower(j.data(), rows, stride, width, out.data(), kernel);
      const Eigen::MatrixXd lower = out.triangularView<Eigen::Lower>();
      const Eigen::MatrixXd expected_lower = expected.triangularView<Eigen::Lower>();
      EXPECT_LT(RelativeError(lower, expected_lower), 1e-14) << "width " << width;
    }
  }
}

TEST(CompressedUtterances, NonFiniteValuesFailTheEvaluation) {
  auto rng = Rng(12);
  const Utterances s = MakeUtterances(rng, 3, 0, 1.0);
  std::vector<std::array<double, kClassBlockSize>> blocks(kClasses);
  for (int v = 0; v < kClasses; ++v)
    train::ToBlock(s.truth.target[static_cast<std::size_t>(v)], s.truth.dominance[static_cast<std::size_t>(v)], blocks[static_cast<std::size_t>(v)].data());
  blocks[2][0] = std::numeric_limits<double>::infinity();
  std::vector<int> live(kClasses);
  for (int v = 0; v < kClasses; ++v) live[static_cast<std::size_t>(v)] = v;
  const train::CompressedUtterancesCost cost(s.train, live);
  Eigen::VectorXd f;
  Eigen::MatrixXd jc;
  EXPECT_FALSE(Compressed(cost, blocks, f, &jc));
  EXPECT_FALSE(Compressed(cost, blocks, f, nullptr));
}

// Ceres' Levenberg–Marquardt through the compressed block and through one block per utterance:
// the same iterations, the same held-out curve and the same model, up to rounding.
TEST(CohenMassaroFit, CompressedBlockTakesTheStepsOfPerUtteranceBlocks) {
  for (const std::uint64_t seed : {3u, 13u}) {
    auto rng = Rng(seed);
    const Utterances s = MakeUtterances(rng, 30, 8, 1.0);
    train::FitOptions options;
    options.max_iterations = 60;
    options.patience = 10;
    train::FitOptions per_utterance = options;
    per_utterance.per_utterance_blocks = true;
    const auto a = train::FitComponent(s.train, s.heldout, kClasses, options);
    const auto b = train::FitComponent(s.train, s.heldout, kClasses, per_utterance);
    EXPECT_EQ(a.iterations, b.iterations) << "seed " << seed;
    EXPECT_EQ(a.best_iteration, b.best_iteration) << "seed " << seed;
    EXPECT_EQ(a.stop_reason, b.stop_reason) << "seed " << seed;
    ASSERT_EQ(a.curve.size(), b.curve.size()) << "seed " << seed;
    for (std::size_t i = 0; i < a.curve.size(); ++i) {
      EXPECT_NEAR(a.curve[i].heldout_rmse, b.curve[i].heldout_rmse, 1e-6 * b.curve[i].heldout_rmse) << "seed " << seed << " " << i;
      EXPECT_NEAR(a.curve[i].train_rmse, b.curve[i].train_rmse, 1e-6 * b.curve[i].train_rmse) << "seed " << seed << " " << i;
    }
    for (int v = 0; v < kClasses; ++v) {
      const auto i = static_cast<std::size_t>(v);
      EXPECT_NEAR(a.parameters.target[i], b.parameters.target[i], 1e-4 * (1 + std::abs(b.parameters.target[i])));
      EXPECT_NEAR(a.parameters.dominance[i].alpha, b.parameters.dominance[i].alpha, 1e-5);
      EXPECT_NEAR(std::log(a.parameters.dominance[i].theta), std::log(b.parameters.dominance[i].theta), 1e-5);
    }
    std::printf("seed %llu: %d iterations, best %d, held-out %.6f / %.6f\n", static_cast<unsigned long long>(seed), a.iterations,
                a.best_iteration, train::Rmse(a.parameters, s.heldout), train::Rmse(b.parameters, s.heldout));
  }
}

}  // namespace
}  // namespace facecap::test

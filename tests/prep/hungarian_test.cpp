// The assignment solver against exhaustive search on small random problems (rectangular both
// ways, with forbidden pairs and a "no assignment" cost), plus the edge cases identify relies on.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "prep/hungarian.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

using prep::Assignment;
using prep::SolveAssignment;

// Exhaustive minimum of Σ assigned cost + unassigned × unassigned rows.
double BruteForce(const Eigen::MatrixXd& cost, double unassigned, int row, std::vector<char>& used) {
  if (row == cost.rows()) return 0.0;
  double best = unassigned + BruteForce(cost, unassigned, row + 1, used);
  for (int j = 0; j < cost.cols(); ++j) {
    const double c = cost(row, j);
    if (used[j] || !std::isfinite(c) || c >= unassigned) continue;
    used[j] = 1;
    best = std::min(best, c + BruteForce(cost, unassigned, row + 1, used));
    used[j] = 0;
  }
  return best;
}

void ExpectConsistent(const Eigen::MatrixXd& cost, double unassigned, const Assignment& a) {
  ASSERT_EQ(a.row_to_col.size(), static_cast<std::size_t>(cost.rows()));
  ASSERT_EQ(a.col_to_row.size(), static_cast<std::size_t>(cost.cols()));
  double total = 0.0;
  for (int i = 0; i < cost.rows(); ++i) {
    const int j = a.row_to_col[i];
    if (j < 0) {
      total += unassigned;
      continue;
    }
    EXPECT_EQ(a.col_to_row[j], i);
    EXPECT_TRUE(std::isfinite(cost(i, j)) && cost(i, j) < unassigned) << "forbidden pair used";
    total += cost(i, j);
  }
  for (int j = 0; j < cost.cols(); ++j)
    if (a.col_to_row[j] >= 0) {
      EXPECT_EQ(a.row_to_col[a.col_to_row[j]], j);
    }
  EXPECT_NEAR(total, a.total_cost, 1e-9);
}

TEST(Hungarian, MatchesBruteForceOnRandomRectangularProblems) {
  auto rng = Rng(11);
  std::uniform_int_distribution<int> size(0, 6);
  std::uniform_real_distribution<double> value(0.0, 10.0), unit(0.0, 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  for (int trial = 0; trial < 1500; ++trial) {
    const int rows = size(rng), cols = size(rng);
    Eigen::MatrixXd cost(rows, cols);
    const double forbid = unit(rng) * 0.6;
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) {
        const double r = unit(rng);
        cost(i, j) = r < forbid ? (r < forbid / 2 ? inf : std::numeric_limits<double>::quiet_NaN()) : value(rng);
      }
    const double unassigned = 1.0 + value(rng);
    const Assignment a = SolveAssignment(cost, unassigned);
    ExpectConsistent(cost, unassigned, a);
    std::vector<char> used(cols, 0);
    EXPECT_NEAR(a.total_cost, BruteForce(cost, unassigned, 0, used), 1e-9) << "trial " << trial;
  }
}

TEST(Hungarian, IntegerTiesAndDenseBlocks) {
  // Small integer costs make many optima; only the objective must match.
  auto rng = Rng(12);
  std::uniform_int_distribution<int> value(0, 3);
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::MatrixXd cost(5, 6);
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 6; ++j) cost(i, j) = value(rng);
    const Assignment a = SolveAssignment(cost, 2.5);
    ExpectConsistent(cost, 2.5, a);
    std::vector<char> used(6, 0);
    EXPECT_NEAR(a.total_cost, BruteForce(cost, 2.5, 0, used), 1e-9);
  }
}

TEST(Hungarian, GatedPairsStayUnassigned) {
  Eigen::MatrixXd cost(2, 2);
  cost << 1.0, 9.0,
          9.0, 7.0;
  const Assignment a = SolveAssignment(cost, 5.0);
  EXPECT_EQ(a.row_to_col[0], 0);
  EXPECT_EQ(a.row_to_col[1], -1);
  EXPECT_EQ(a.col_to_row[1], -1);
  EXPECT_DOUBLE_EQ(a.total_cost, 6.0);
}

TEST(Hungarian, GlobalBeatsGreedy) {
  // Greedy would give row 0 column 0 (cost 1) and leave row 1 with 10; the optimum crosses.
  Eigen::MatrixXd cost(2, 2);
  cost << 1.0, 2.0,
          3.0, 10.0;
  const Assignment a = SolveAssignment(cost, 100.0);
  EXPECT_EQ(a.row_to_col[0], 1);
  EXPECT_EQ(a.row_to_col[1], 0);
  EXPECT_DOUBLE_EQ(a.total_cost, 5.0);
}

TEST(Hungarian, EmptyAndLargeSparseProblems) {
  EXPECT_TRUE(SolveAssignment(Eigen::MatrixXd(0, 3), 1.0).row_to_col.empty());
  const Assignment none = SolveAssignment(Eigen::MatrixXd(3, 0), 1.0);
  EXPECT_EQ(none.row_to_col, std::vector<int>(3, -1));
  EXPECT_DOUBLE_EQ(none.total_cost, 3.0);
  // A marker-like problem: 40 rows, 50 columns, each row near one column.
  auto rng = Rng(13);
  std::uniform_real_distribution<double> noise(0.0, 0.5);
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(40, 50, 100.0);
  for (int i = 0; i < 40; ++i) cost(i, (i * 7) % 50) = noise(rng);
  const Assignment a = SolveAssignment(cost, 6.0);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(a.row_to_col[i], (i * 7) % 50);
}

}  // namespace
}  // namespace facecap::test

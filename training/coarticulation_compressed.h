#pragma once
// Every training utterance of one component fit as ONE Ceres residual block, for Ceres'
// Levenberg–Marquardt: 5 × classes + 1 residuals instead of one block of a residual per frame
// for each utterance.
//
// Why it is the same iteration: Levenberg–Marquardt (and Ceres' bounded line search) uses the
// residuals r and the Jacobian J only through the cost ½‖r‖², the gradient Jᵀr, the Gauss–Newton
// matrix JᵀJ, the column norms of J (the damping diagonal and the Jacobi scaling) and the cost of
// the linear model after a step, ½‖r + Jδ‖². With JᵀJ = RᵀR (R = √D Lᵀ P from the pivoted LDLᵀ of
// JᵀJ, n × n, n = 5 × classes), q = R⁻ᵀ Jᵀr is the projection of r onto J's column space in the
// orthonormal basis J R⁻¹, and ρ² = ‖r‖² − ‖q‖² what is left of r outside it. The block
// [q; ρ] with Jacobian [R; 0] has the same cost (‖q‖² + ρ² = ‖r‖²), gradient (Rᵀq = Jᵀr),
// Gauss–Newton matrix and column norms (RᵀR = JᵀJ), and the same model cost of every step
// (‖q + Rδ‖² + ρ² = ‖r + Jδ‖², r + Jδ splitting into its parts inside and outside that span). So
// Ceres takes the same steps, accepts the same ones and damps them the same way; in exact
// arithmetic the iterations are those of one residual block per utterance. What Ceres handles
// per iteration shrinks from (frames × 5 × classes-in-the-utterance) numbers per utterance,
// several passes each (zeroing, validity checks, gradient, scaling, the block-sparse JᵀJ, model
// cost), to 136 × 135 at paper scale; JᵀJ is accumulated here per utterance over the classes it
// holds (NormalMatrixLower), then factored once (135 × 135).
//
// [q; ρ] are not a differentiable function of the parameters whose derivative is [R; 0] (R
// changes with the point), so this block is not for ceres::GradientChecker: the per-utterance
// derivatives it is built from are (CohenMassaroUtteranceCost), and the tests check the five
// quantities above against the per-utterance blocks.
//
// Each point is evaluated once: Ceres asks at the same point for the gradient (its projected line
// search at the bounds), the cost (the trial step) and the Jacobian (the accepted step), and the
// cost function keeps the last point's evaluation. A cost-only request at a new point evaluates
// values only (the pruned, vectorised path) and returns [0; ‖r‖].
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>

#include "training/coarticulation_fit.h"

namespace facecap::train {

// The lower triangle of JᵀJ (row-major, width × width, into `out`; the upper triangle is left
// as it is) of one utterance's Jacobian J: rows × stride, row-major, stride a multiple of 8 and
// the columns past `width` zero. Rows where a group of columns is zero are skipped for it. kAuto
// uses AVX2 + FMA tiles where the CPU has them, kPortable Eigen's rank update; the two agree to
// rounding.
void NormalMatrixLower(const double* j, std::int64_t rows, std::int64_t stride, std::int64_t width, double* out,
                       ValuesKernel kernel = ValuesKernel::kAuto);

class CompressedUtterancesCost final : public ceres::CostFunction {
 public:
  // `live`: the classes whose blocks are this cost's parameter blocks, ascending; every class of
  // every training plan must be among them. `train` must outlive the cost.
  CompressedUtterancesCost(const std::vector<FitData>& train, std::vector<int> live);
  // Not thread-safe (it keeps the last point's evaluation): one residual block, so Ceres calls it
  // from one thread.
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  struct Counts {
    std::int64_t value_evaluations = 0;     // points evaluated for the cost only
    std::int64_t jacobian_evaluations = 0;  // points evaluated with Jacobians
    std::int64_t reused = 0;                // calls answered from the last point's evaluation
  };
  const Counts& counts() const { return counts_; }

 private:
  struct Point {
    std::vector<double> parameters;  // 5 per live class, in `live_` order
    bool valid = false, finite = false, linearised = false;
    double squared_norm = 0.0;       // ‖r‖²
    Eigen::VectorXd q;               // R⁻ᵀ Jᵀr
    double rho = 0.0;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r_factor;  // R (n × n)
  };
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  bool Matches(double const* const* parameters) const;
  void EvaluateValues(double const* const* parameters) const;
  void Linearise(double const* const* parameters) const;

  const std::vector<FitData>& train_;
  std::vector<int> live_;
  std::vector<std::vector<int>> local_live_;  // per utterance, per plan block: index into live_
  int n_;                                     // 5 × live classes
  mutable Point point_;
  mutable Counts counts_;
  // Scratch reused across evaluations.
  mutable std::vector<double> values_, jacobian_;
  mutable RowMajorMatrix utterance_normal_;
  mutable Eigen::VectorXd utterance_gradient_;
  mutable Eigen::MatrixXd normal_;
};

}  // namespace facecap::train

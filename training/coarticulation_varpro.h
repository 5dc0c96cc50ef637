#pragma once
// Variable projection (Golub & Pereyra) for one component's Cohen-Massaro fit: z = Σ_v W_v(d)·T_v
// is linear in the targets T, so for given dominance parameters d = [log A, log θ, log φ, α] per
// class the best targets are a small linear least-squares solve (one equation per class, the
// target prior as its ridge), and the solver steps in d alone on
//   f(d) = min_T ½ Σ (W(d)·T − y)² + ½ λ_T² Σ (T − T₀)² + ½ λ_d² Σ (d − d₀)².
// Each step is Levenberg–Marquardt on the reduced problem with Kaufman's approximation of its
// Jacobian: at T = T*(d) the Gauss–Newton matrix of the joint problem, [[A, C], [Cᵀ, D]] with
// A = WᵀW + λ_T², C = Wᵀ·∂z/∂d, D = (∂z/∂d)ᵀ∂z/∂d + λ_d², is reduced to its Schur complement
// D − Cᵀ A⁻¹ C (the Jacobian projected off the targets' span), and the gradient is exact (the
// targets' part vanishes at T*). Every block of the joint matrix is accumulated per utterance
// over only the classes it holds, as the joint Ceres problem does; the reduced matrix is dense
// but only 4 × classes wide. Box bounds (α, the reach bound on the rates, |log A|) are kept by
// freezing a variable at its bound while the gradient presses it outward and clamping the step.
//
// The same loop without the projection (project_targets = false) is Levenberg–Marquardt on the
// joint problem, the targets stepped with the dominance (δT = −A_μ⁻¹ (g_T + C δd), A damped as
// Ceres damps it) and only eliminated from the linear solve: Ceres' method, but one evaluation
// per iteration (the trial point's W and factors are the next linearisation) and the 4 × classes
// dense reduced system instead of the block-sparse one of 5 × classes.
#include <array>
#include <string>
#include <vector>

#include <ceres/iteration_callback.h>

#include "training/coarticulation_fit.h"

namespace facecap::train {

struct VariableProjectionProblem {
  const std::vector<FitData>* train = nullptr;
  // Every class's block [T, log A, log θ, log φ, α]; the live ones (`live`, seen in training) are
  // updated in place after every iteration: targets T*(d) and the current d.
  std::vector<std::array<double, kClassBlockSize>>* blocks = nullptr;
  std::vector<int> live;
  std::vector<std::array<double, kClassBlockSize>> centre;  // the priors' centres, per class
  double target_weight = 0.0;                               // λ_T
  double shape_weight = 0.0;                                // λ_d
  std::array<double, kClassBlockSize> lower{}, upper{};     // bounds of entries 1–4 (0 unused)
  // true: variable projection (the targets re-solved at every point); false: the same
  // Levenberg–Marquardt on the joint problem, the targets stepped with the dominance and only
  // eliminated from the linear solve.
  bool project_targets = true;
  int max_iterations = 40;
  double function_tolerance = 1e-7;
};

struct VariableProjectionSummary {
  enum class Termination { kConverged, kNoConvergence, kUserSuccess, kFailure };
  Termination termination = Termination::kNoConvergence;
  std::string message;
};

// Runs the reduced Levenberg–Marquardt. `callback` is called as Ceres calls its iteration
// callbacks (iteration 0 at the start, then after every iteration with step_is_successful and the
// total cost ½‖r‖² + priors), with the live blocks already holding the current parameters;
// SOLVER_TERMINATE_SUCCESSFULLY stops it (kUserSuccess).
VariableProjectionSummary SolveByVariableProjection(const VariableProjectionProblem& problem,
                                                    ceres::IterationCallback& callback);

}  // namespace facecap::train

#pragma once
// The Ceres problem of one component's Cohen-Massaro fit (training/coarticulation_fit.h): the data
// term as residual blocks over windows of each training utterance, plus the weak priors, the box
// on α and the reach bound on the rates. Both solvers (Levenberg–Marquardt and the quasi-Newton
// comparison) minimise this one problem.
//
// Why windows: one block per utterance made every frame's Jacobian row dense over every class of
// the sentence, and Ceres assembled the normal equations from those dense blocks (a fifth of a fit
// in J^T J alone). A frame only sees the segments the pruning keeps (about a second either way at
// the start, less as the rates grow), so a block of a few hundred milliseconds of frames depends
// on a fraction of the classes. The windows are chosen from the parameters at build time with a
// margin on the pruning cut-off; Holds() checks them at the current parameters, and the solvers
// rebuild when a class has come to reach a window that does not list it.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <ceres/problem.h>

#include "training/coarticulation_fit.h"

namespace facecap::train {

// Parameter blocks of every class, [T, log A, log θ, log φ, α] each.
using ClassBlocks = std::vector<std::array<double, kClassBlockSize>>;

// Weak prior of one class towards its initial values (weights as in FitOptions::prior_weight).
struct ClassPrior {
  double target_weight = 0.0;
  double shape_weight = 0.0;
  std::array<double, kClassBlockSize> centre{};
  double Weight(int j) const { return j == 0 ? target_weight : shape_weight; }
  double Cost(const double* p) const;  // ½ Σ (weight·(p − centre))²
};

// Extra log-weight beyond the plan's pruning cut-off when choosing a window's segments, so that
// the parameters can move for a while before Holds() fails.
inline constexpr double kWindowCutMargin = 10.0;

class FitProblem {
 public:
  // `blocks` (every class) and `train` must outlive the problem. priors[v] is set for every class
  // that occurs in a training utterance: those are the problem's parameter blocks.
  // window_times = 0: one residual block per utterance.
  FitProblem(const std::vector<FitData>& train, ClassBlocks& blocks, std::vector<std::optional<ClassPrior>> priors,
             double min_log_rate, std::int64_t window_times);
  ~FitProblem();

  // Rebuilds the Ceres problem with windows chosen at the current blocks.
  void Rebuild();
  // Every window still lists every segment that matters for its frames at the current blocks.
  bool Holds() const;
  ceres::Problem& problem() { return *problem_; }
  double PriorCost() const;
  std::vector<double*> ParameterBlocks() const;  // the classes with a prior, ascending
  int builds() const { return builds_; }
  std::int64_t residual_blocks() const { return residual_blocks_; }

 private:
  const std::vector<FitData>& train_;
  ClassBlocks& blocks_;
  std::vector<std::optional<ClassPrior>> priors_;
  double min_log_rate_;
  std::int64_t window_times_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<std::vector<PlanWindow>> windows_;               // per training utterance
  std::vector<std::vector<std::unique_ptr<UtterancePlan>>> parts_;  // their plans, which the costs point at
  int builds_ = 0;
  std::int64_t residual_blocks_ = 0;
};

}  // namespace facecap::train

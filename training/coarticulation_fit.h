#pragma once
// Fitting one PCA component's Cohen-Massaro parameters (targets and dominance per viseme class) by
// least squares (Levenberg–Marquardt with the targets eliminated from each step, or the same
// through Ceres; analytic Jacobians), with early stopping on
// held-out utterances as in Beskow & Nordenberg §5: after every iteration an IterationCallback
// measures the held-out RMSE at the current parameters, keeps the best ones, and stops the solver
// when the held-out error has not improved for `patience` iterations. The kept parameters are the
// best held-out ones, so the reported held-out curve has its minimum at the returned model.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/articulation/cohen_massaro.h"
#include "training/coarticulation_cost.h"

namespace facecap::train {

struct FitOptions {
  // Levenberg–Marquardt on the residuals through Ceres, or the paper's classic approach on the same
  // objective: a quasi-Newton method (BFGS with line search) on its gradient, α kept in its box by
  // α = lo + (hi − lo)·σ(u). The second exists to be compared against (bench_training). Variable
  // projection: Levenberg–Marquardt on the dominance parameters alone, the targets solved for at
  // every point. Schur: the same Levenberg–Marquardt as Ceres' on the joint problem, but the
  // targets eliminated from each step's linear solve and one evaluation per iteration
  // (training/coarticulation_varpro.h; docs/model.md §5 measures all four).
  enum class Method { kLevenbergMarquardt, kQuasiNewton, kVariableProjection, kLevenbergMarquardtSchur };
  // The default is Ceres' Levenberg–Marquardt: the design fits with Ceres. With the utterances
  // as one compressed residual block (per_utterance_blocks below) it is 2.2–2.5× faster than
  // quasi-Newton in CPU at paper scale (docs/model.md §5). The Schur loop takes the same steps in
  // facecap's own loop; it is an option, measured, not the default.
  Method method = Method::kLevenbergMarquardt;
  int max_iterations = 40;         // solver iterations (successful or not)
  // Successful iterations without a held-out improvement before stopping. The held-out error of
  // the first iterations is not monotone (a step that helps the training frames can hurt held-out
  // ones for a few iterations before both fall): with 5, the paper-scale afraid model's first
  // component stopped at iteration 6 with a held-out error 14 % above what 8 reaches.
  int patience = 8;
  double initial_rate = 30.0;      // θ = φ at the start (s^−α with α = 1): dominance ≈ e^−1 at 33 ms
  double initial_alpha = 1.0;
  // Weight of the weak priors towards the initial values: on each target (as prior_weight² of
  // a frame at the least-squares start) and on log A, log θ, log φ and α (relative to the
  // component's RMS). They fix the scale of A (z is invariant to scaling every A), keep the
  // targets of classes that are always out-dominated from drifting along a flat direction, and
  // keep rarely seen classes in shape; with thousands of frames they do not move well-observed
  // classes measurably.
  double prior_weight = 0.05;
  double function_tolerance = 1e-7;
  // How far a dominance function may reach (s): its log-dominance must have fallen by
  // kSynthesisLogWeight (the depth synthesis prunes at) within this distance of the segment
  // centre, on both sides: θ·R^α ≥ L and φ·R^α ≥ L. Without it the fit produced classes whose
  // dominance falls by 12 only after hours (θ = 0.047 s^−½), which every frame of a long synthesis
  // then sums. Given to the solvers as a lower bound on log θ and log φ (MinimumLogRate): exact
  // for R = 1 s, for longer R exact at α = 0.5 and tighter for larger α (at R = 4 s: θ, φ ≥ 6,
  // reach 4 s at α = 0.5, 2 s at α = 1, 1.2 s at α = 4). 4 s from the paper-scale measurements
  // (docs/model.md, "Reach"): 1 s cost 3 % held-out error in every emotion. 0 = unbounded.
  double max_reach_s = 4.0;
  int threads = 1;                 // Ceres threads for this one problem (Ceres LM only)
  // Ceres LM only: one residual block per utterance instead of all of them as one compressed
  // block (training/coarticulation_compressed.h). The same iteration at about twice the CPU;
  // kept to measure against (bench_training) and to check the compressed block (the tests).
  bool per_utterance_blocks = false;
  // Throws OptionsError naming the field: max_iterations >= 1, patience >= 1, initial_rate > 0
  // inside the reach bound and below core::kMaxDominanceRate, initial_alpha in [kMinDominanceAlpha, kMaxDominanceAlpha],
  // prior_weight >= 0, function_tolerance > 0, max_reach_s >= 0, threads >= 1.
  void Check() const;
};

// The distance (s) at which a dominance side with `rate` (s^−α) and shape α has fallen by `depth`
// in log: (depth / rate)^(1/α).
double DominanceReach(double rate, double alpha, double depth = kSynthesisLogWeight);
// The lower bound on log θ and log φ that keeps DominanceReach ≤ max_reach_s for every α in
// [kMinDominanceAlpha, kMaxDominanceAlpha]: log L − α·log R at the α where that is largest (any α
// when R = 1 s). −∞ when max_reach_s is 0 (unbounded).
double MinimumLogRate(double max_reach_s);

// The measured trajectory of one component over one utterance: `values[k]` belongs to plan time k.
struct FitData {
  const UtterancePlan* plan = nullptr;
  std::vector<double> values;
};

struct IterationRecord {
  int iteration = 0;          // 0 = the initial parameters
  double train_rmse = 0.0;    // score units, data term only
  double heldout_rmse = 0.0;
};

struct ComponentFit {
  core::CohenMassaroParameters parameters;  // every class; unseen ones keep the initial values
  std::vector<std::int64_t> frames_per_class;  // training frames inside a segment of the class
  std::vector<IterationRecord> curve;          // successful iterations, in order
  int best_iteration = 0;
  int iterations = 0;                          // solver iterations run
  std::string stop_reason;
  double seconds = 0.0;
  // Classes with training frames: the only ones the fit could learn.
  bool Fitted(int v) const { return frames_per_class[static_cast<std::size_t>(v)] > 0; }
};

// Progress after each successful iteration (for the CLI line and the studio's curve).
using FitProgress = std::function<void(const IterationRecord&)>;

// Initial targets: the least-squares targets under the initial dominance (z is linear in T),
// with a small ridge towards the mean so unseen classes stay finite.
std::vector<double> InitialTargets(const std::vector<FitData>& train, int class_count, const FitOptions& options);

// Throws Error when `train` or `heldout` is empty or a plan's classes are outside class_count.
ComponentFit FitComponent(const std::vector<FitData>& train, const std::vector<FitData>& heldout, int class_count,
                          const FitOptions& options, const FitProgress& progress = {});

// RMSE of `parameters` over `data` (score units).
double Rmse(const core::CohenMassaroParameters& parameters, const std::vector<FitData>& data);

}  // namespace facecap::train

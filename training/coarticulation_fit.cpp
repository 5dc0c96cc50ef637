#include "training/coarticulation_fit.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/options.h"
#include "training/coarticulation_compressed.h"
#include "training/coarticulation_varpro.h"

namespace facecap::train {
namespace {

constexpr const char* kOwner = "fit";

// Parameter blocks of every class, [T, log A, log θ, log φ, α] each.
using Blocks = std::vector<std::array<double, kClassBlockSize>>;

std::vector<const double*> BlocksOf(const UtterancePlan& plan, const Blocks& blocks) {
  std::vector<const double*> out;
  for (int v : plan.classes) out.push_back(blocks[static_cast<std::size_t>(v)].data());
  return out;
}

double SquaredError(const Blocks& blocks, const std::vector<FitData>& data, std::int64_t& count) {
  double sum = 0.0;
  std::vector<double> z;
  for (const FitData& d : data) {
    z.resize(d.values.size());
    const auto pointers = BlocksOf(*d.plan, blocks);
    EvaluatePlan(*d.plan, pointers.data(), z.data(), nullptr);
    for (std::size_t k = 0; k < z.size(); ++k) sum += (z[k] - d.values[k]) * (z[k] - d.values[k]);
    count += static_cast<std::int64_t>(z.size());
  }
  return sum;
}

double BlocksRmse(const Blocks& blocks, const std::vector<FitData>& data) {
  std::int64_t count = 0;
  const double sum = SquaredError(blocks, data, count);
  return count > 0 ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
}

// Weak priors towards the initial values: on the target (weight `target_weight`, score units, as
// if a few hundredths of a frame sat at the least-squares start) and on log A, log θ, log φ and
// α (weight `shape_weight`). A class whose segments are always out-dominated by their neighbours
// has almost no gradient; without the prior its target drifts without bound along that flat
// direction and explodes on new sentences where the class does get weight.
struct Prior {
  double target_weight;
  double shape_weight;
  std::array<double, kClassBlockSize> centre;
  double Weight(int j) const { return j == 0 ? target_weight : shape_weight; }
  void operator()(const double* p, double* r) const {
    for (int j = 0; j < kClassBlockSize; ++j) r[j] = Weight(j) * (p[j] - centre[static_cast<std::size_t>(j)]);
  }
};

class PriorCost final : public ceres::SizedCostFunction<kClassBlockSize, kClassBlockSize> {
 public:
  explicit PriorCost(Prior prior) : prior_(prior) {}
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    prior_(p[0], r);
    if (j && j[0]) {
      std::fill_n(j[0], kClassBlockSize * kClassBlockSize, 0.0);
      for (int row = 0; row < kClassBlockSize; ++row) j[0][row * kClassBlockSize + row] = prior_.Weight(row);
    }
    return true;
  }
  double Cost(const double* p) const {
    std::array<double, kClassBlockSize> r{};
    prior_(p, r.data());
    double c = 0;
    for (double v : r) c += 0.5 * v * v;
    return c;
  }

 private:
  Prior prior_;
};

// Box bounds of the log parameters besides the reach bound (core/articulation/cohen_massaro.h says why).
const double kMaxLogRate = std::log(core::kMaxDominanceRate);
const double kMaxLogMagnitude = std::log(core::kMaxDominanceMagnitude);

// The objective in the quasi-Newton method's unbounded variables: per class [T, log A, u_θ, u_φ,
// u_α] with log θ (likewise φ) kept between the reach bound MinimumLogRate and kMaxLogRate, and
// log A within ±kMaxLogMagnitude, by softplus steps (BoundedLog), and α = lo + (hi − lo)·σ(u_α). Values and gradients come from the
// Ceres problem itself (Problem::Evaluate), so both methods minimise exactly the same sum of
// squares and priors under the same bounds.
class UnboundedObjective final : public ceres::FirstOrderFunction {
 public:
  UnboundedObjective(ceres::Problem& problem, std::vector<double*> order, double min_log_rate)
      : problem_(problem), order_(std::move(order)), rate_{min_log_rate, kMaxLogRate},
        magnitude_{-kMaxLogMagnitude, kMaxLogMagnitude} {}

  static double Alpha(double u) {
    return core::kMinDominanceAlpha + (core::kMaxDominanceAlpha - core::kMinDominanceAlpha) / (1.0 + std::exp(-u));
  }
  static double U(double alpha) {
    const double s = std::clamp((alpha - core::kMinDominanceAlpha) / (core::kMaxDominanceAlpha - core::kMinDominanceAlpha),
                                1e-9, 1.0 - 1e-9);
    return std::log(s / (1.0 - s));
  }
  // A log parameter p kept in (lo, hi) smoothly: p = hi − softplus(hi − lo − softplus(u)), or
  // hi − softplus(hi − u) without a lower bound. Away from the bounds p ≈ lo + u (or u): the slope
  // is 1 there, so the method's steps are those of the unbounded log.
  struct BoundedLog {
    double lo, hi;
    static double Softplus(double x) { return x > 30.0 ? x : std::log1p(std::exp(x)); }  // exact to 1e-13 past 30
    static double InverseSoftplus(double y) {
      y = std::max(y, 1e-12);
      return y > 30.0 ? y : std::log(std::expm1(y));
    }
    static double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
    bool HasLower() const { return std::isfinite(lo); }
    double Value(double u) const { return hi - Softplus(HasLower() ? hi - lo - Softplus(u) : hi - u); }
    double Slope(double u) const {
      return HasLower() ? Sigmoid(hi - lo - Softplus(u)) * Sigmoid(u) : Sigmoid(hi - u);
    }
    double U(double p) const {
      const double inner = InverseSoftplus(hi - p);
      return HasLower() ? InverseSoftplus(hi - lo - inner) : hi - inner;
    }
  };
  // The map of block entry j (0 T, 1 log A, 2 log θ, 3 log φ; α has its own).
  const BoundedLog* LogMap(int j) const { return j == 1 ? &magnitude_ : (j == 2 || j == 3) ? &rate_ : nullptr; }

  // x ↔ the live blocks (in `order_`).
  void ToBlocks(const double* x) const {
    for (std::size_t b = 0; b < order_.size(); ++b)
      for (int j = 0; j < kClassBlockSize; ++j) {
        const double u = x[b * kClassBlockSize + j];
        order_[b][j] = j == 4 ? Alpha(u) : LogMap(j) ? LogMap(j)->Value(u) : u;
      }
  }
  std::vector<double> FromBlocks() const {
    std::vector<double> x(order_.size() * kClassBlockSize);
    for (std::size_t b = 0; b < order_.size(); ++b)
      for (int j = 0; j < kClassBlockSize; ++j) {
        const double p = order_[b][j];
        x[b * kClassBlockSize + j] = j == 4 ? U(p) : LogMap(j) ? LogMap(j)->U(p) : p;
      }
    return x;
  }

  bool Evaluate(const double* x, double* cost, double* gradient) const override {
    ToBlocks(x);
    ceres::Problem::EvaluateOptions evaluate;
    evaluate.parameter_blocks = order_;
    std::vector<double> g;
    if (!problem_.Evaluate(evaluate, cost, nullptr, gradient ? &g : nullptr, nullptr)) return false;
    if (gradient)
      for (std::size_t i = 0; i < g.size(); ++i) {
        const int j = static_cast<int>(i % kClassBlockSize);
        double chain = 1.0;
        if (j == 4) {  // dα/du = (hi − lo)·σ(u)(1 − σ(u))
          const double sigma = 1.0 / (1.0 + std::exp(-x[i]));
          chain = (core::kMaxDominanceAlpha - core::kMinDominanceAlpha) * sigma * (1.0 - sigma);
        } else if (LogMap(j)) {
          chain = LogMap(j)->Slope(x[i]);
        }
        gradient[i] = g[i] * chain;
      }
    return true;
  }
  int NumParameters() const override { return static_cast<int>(order_.size()) * kClassBlockSize; }

 private:
  ceres::Problem& problem_;
  std::vector<double*> order_;
  BoundedLog rate_, magnitude_;
};

// Records the curve, keeps the best held-out parameters, stops after `patience` stale iterations.
class EarlyStopping final : public ceres::IterationCallback {
 public:
  EarlyStopping(Blocks& live, const std::vector<FitData>& heldout, std::int64_t train_count,
                std::function<double()> prior_cost, const FitOptions& options, const FitProgress& progress,
                ComponentFit& fit)
      : live_(live), heldout_(heldout), train_count_(train_count), prior_cost_(std::move(prior_cost)),
        options_(options), progress_(progress), fit_(fit), best_(live) {}

  // Called first at every iteration (the quasi-Newton method brings its variables to the blocks).
  void SetBeforeEach(std::function<void()> sync) { sync_ = std::move(sync); }

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (sync_) sync_();
    fit_.iterations = summary.iteration;
    if (summary.iteration > 0 && !summary.step_is_successful) return ceres::SOLVER_CONTINUE;
    IterationRecord record;
    record.iteration = summary.iteration;
    const double data_cost = std::max(0.0, summary.cost - prior_cost_());
    record.train_rmse = std::sqrt(2.0 * data_cost / static_cast<double>(train_count_));
    record.heldout_rmse = BlocksRmse(live_, heldout_);
    fit_.curve.push_back(record);
    if (progress_) progress_(record);
    if (fit_.curve.size() == 1 || record.heldout_rmse < best_rmse_) {
      best_rmse_ = record.heldout_rmse;
      best_ = live_;
      fit_.best_iteration = record.iteration;
      stale_ = 0;
    } else if (++stale_ >= options_.patience) {
      stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool stopped() const { return stopped_; }
  const Blocks& best() const { return best_; }

 private:
  Blocks& live_;
  const std::vector<FitData>& heldout_;
  std::int64_t train_count_;
  std::function<double()> prior_cost_;
  const FitOptions& options_;
  const FitProgress& progress_;
  ComponentFit& fit_;
  Blocks best_;
  std::function<void()> sync_;
  double best_rmse_ = 0.0;
  int stale_ = 0;
  bool stopped_ = false;
};

void CheckData(const std::vector<FitData>& data, int class_count, const char* what) {
  if (data.empty()) throw Error(std::string("Cohen-Massaro fit: no ") + what + " utterances");
  for (const FitData& d : data) {
    FACECAP_CHECK(d.plan != nullptr && d.values.size() == d.plan->rows.size());
    core::CheckSegments(d.plan->segments, class_count);
  }
}

core::CohenMassaroParameters ToParameters(const Blocks& blocks) {
  core::CohenMassaroParameters p;
  for (const auto& b : blocks) {
    p.target.push_back(b[0]);
    p.dominance.push_back(DominanceOf(b.data()));
  }
  return p;
}

}  // namespace

void FitOptions::Check() const {
  CheckOption(max_iterations >= 1, kOwner, "max_iterations", max_iterations, "must be >= 1");
  CheckOption(patience >= 1, kOwner, "patience", patience, "must be >= 1");
  CheckOption(std::isfinite(initial_rate) && initial_rate > 0, kOwner, "initial_rate", initial_rate, "must be > 0");
  CheckOption(initial_alpha >= core::kMinDominanceAlpha && initial_alpha <= core::kMaxDominanceAlpha, kOwner,
              "initial_alpha", initial_alpha, "must be in " + core::DominanceAlphaRange());
  CheckOption(std::isfinite(prior_weight) && prior_weight >= 0, kOwner, "prior_weight", prior_weight, "must be >= 0");
  CheckOption(function_tolerance > 0, kOwner, "function_tolerance", function_tolerance, "must be > 0");
  CheckOption(std::isfinite(max_reach_s) && max_reach_s >= 0, kOwner, "max_reach_s", max_reach_s,
              "must be >= 0 (0 = unbounded)");
  CheckOption(std::log(initial_rate) > MinimumLogRate(max_reach_s), kOwner, "initial_rate", initial_rate,
              "must be above the reach bound's minimum rate " + std::to_string(std::exp(MinimumLogRate(max_reach_s))) +
                  " for max_reach_s = " + std::to_string(max_reach_s));
  CheckOption(initial_rate < core::kMaxDominanceRate, kOwner, "initial_rate", initial_rate,
              "must be below the rates' upper bound " + std::to_string(core::kMaxDominanceRate));
  CheckOption(threads >= 1, kOwner, "threads", threads, "must be >= 1");
}

double DominanceReach(double rate, double alpha, double depth) { return std::pow(depth / rate, 1.0 / alpha); }

double MinimumLogRate(double max_reach_s) {
  if (!(max_reach_s > 0)) return -std::numeric_limits<double>::infinity();
  // θ·R^α ≥ L ⇔ log θ ≥ log L − α log R; one box bound for every α takes the α where the right
  // side is largest: the smallest α when R > 1 s, the largest when R < 1 s.
  const double log_r = std::log(max_reach_s);
  const double alpha = log_r > 0 ? core::kMinDominanceAlpha : core::kMaxDominanceAlpha;
  return std::log(kSynthesisLogWeight) - alpha * log_r;
}

std::vector<double> InitialTargets(const std::vector<FitData>& train, int class_count, const FitOptions& options) {
  const core::DominanceParameters start{1.0, options.initial_rate, options.initial_rate, options.initial_alpha};
  Blocks blocks(static_cast<std::size_t>(class_count));
  for (auto& b : blocks) ToBlock(0.0, start, b.data());
  // Normal equations of the linear problem in T: Σ Wᵀ W T = Σ Wᵀ y, W = ∂z/∂T (the Jacobian's
  // first column per block, evaluated at T = 0 since it does not depend on T).
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(class_count, class_count);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(class_count);
  double mean = 0.0;
  std::int64_t count = 0;
  for (const FitData& d : train) {
    const UtterancePlan& plan = *d.plan;
    const auto times = static_cast<Eigen::Index>(plan.rows.size());
    std::vector<std::vector<double>> jac(plan.classes.size(), std::vector<double>(static_cast<std::size_t>(times * kClassBlockSize)));
    std::vector<double*> jac_ptr;
    for (auto& j : jac) jac_ptr.push_back(j.data());
    std::vector<double> z(static_cast<std::size_t>(times));
    const auto pointers = BlocksOf(plan, blocks);
    EvaluatePlan(plan, pointers.data(), z.data(), jac_ptr.data());
    Eigen::MatrixXd w(times, static_cast<Eigen::Index>(plan.classes.size()));
    for (std::size_t b = 0; b < plan.classes.size(); ++b)
      for (Eigen::Index k = 0; k < times; ++k) w(k, static_cast<Eigen::Index>(b)) = jac[b][static_cast<std::size_t>(k * kClassBlockSize)];
    const Eigen::Map<const Eigen::VectorXd> y(d.values.data(), times);
    const Eigen::MatrixXd wtw = w.transpose() * w;
    const Eigen::VectorXd wty = w.transpose() * y;
    for (std::size_t a = 0; a < plan.classes.size(); ++a) {
      rhs[plan.classes[a]] += wty[static_cast<Eigen::Index>(a)];
      for (std::size_t b = 0; b < plan.classes.size(); ++b)
        normal(plan.classes[a], plan.classes[b]) += wtw(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
    }
    mean += y.sum();
    count += times;
  }
  mean /= static_cast<double>(std::max<std::int64_t>(count, 1));
  // Ridge towards the mean: negligible against thousands of frames, decisive for unseen classes.
  const double ridge = 1e-3 * std::max(1.0, normal.diagonal().maxCoeff());
  normal.diagonal().array() += ridge;
  rhs.array() += ridge * mean;
  const Eigen::VectorXd targets = normal.ldlt().solve(rhs);
  return {targets.data(), targets.data() + targets.size()};
}

double Rmse(const core::CohenMassaroParameters& parameters, const std::vector<FitData>& data) {
  Blocks blocks(static_cast<std::size_t>(parameters.class_count()));
  for (int v = 0; v < parameters.class_count(); ++v)
    ToBlock(parameters.target[static_cast<std::size_t>(v)], parameters.dominance[static_cast<std::size_t>(v)],
            blocks[static_cast<std::size_t>(v)].data());
  return BlocksRmse(blocks, data);
}

ComponentFit FitComponent(const std::vector<FitData>& train, const std::vector<FitData>& heldout, int class_count,
                          const FitOptions& options, const FitProgress& progress) {
  options.Check();
  CheckData(train, class_count, "training");
  CheckData(heldout, class_count, "held-out");
  const auto started = std::chrono::steady_clock::now();
  ComponentFit fit;
  fit.frames_per_class.assign(static_cast<std::size_t>(class_count), 0);
  std::int64_t train_count = 0;
  double sum_sq = 0.0, sum = 0.0;
  for (const FitData& d : train) {
    for (std::size_t k = 0; k < d.values.size(); ++k) {
      const double t = d.plan->times_s[k];
      for (const auto& s : d.plan->segments)
        if (t >= s.start_s && t < s.end_s) {
          ++fit.frames_per_class[static_cast<std::size_t>(s.viseme)];
          break;
        }
      sum += d.values[k];
      sum_sq += d.values[k] * d.values[k];
    }
    train_count += static_cast<std::int64_t>(d.values.size());
  }
  if (train_count == 0) throw Error("Cohen-Massaro fit: the training utterances have no valid frames");
  const double mean = sum / static_cast<double>(train_count);
  const double rms = std::sqrt(std::max(sum_sq / static_cast<double>(train_count) - mean * mean, 1e-12));

  const core::DominanceParameters start{1.0, options.initial_rate, options.initial_rate, options.initial_alpha};
  const std::vector<double> targets = InitialTargets(train, class_count, options);
  Blocks blocks(static_cast<std::size_t>(class_count));
  for (int v = 0; v < class_count; ++v) ToBlock(targets[static_cast<std::size_t>(v)], start, blocks[static_cast<std::size_t>(v)].data());

  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  // Ceres' Levenberg–Marquardt gets every utterance as one compressed residual block (the same
  // iteration at a fraction of Ceres' work, training/coarticulation_compressed.h); the other
  // methods, and this one on request, one block per utterance.
  const bool compressed = options.method == FitOptions::Method::kLevenbergMarquardt && !options.per_utterance_blocks;
  if (compressed) {
    std::vector<int> live;
    for (const FitData& d : train) live.insert(live.end(), d.plan->classes.begin(), d.plan->classes.end());
    std::sort(live.begin(), live.end());
    live.erase(std::unique(live.begin(), live.end()), live.end());
    std::vector<double*> pointers;
    for (int v : live) pointers.push_back(blocks[static_cast<std::size_t>(v)].data());
    problem.AddResidualBlock(new CompressedUtterancesCost(train, std::move(live)), nullptr, pointers);
  } else {
    for (const FitData& d : train) {
      std::vector<double*> pointers;
      for (int v : d.plan->classes) pointers.push_back(blocks[static_cast<std::size_t>(v)].data());
      problem.AddResidualBlock(new CohenMassaroUtteranceCost(d.plan, d.values.data()), nullptr, pointers);
    }
  }
  std::vector<const PriorCost*> priors;
  const double min_log_rate = MinimumLogRate(options.max_reach_s);
  for (int v = 0; v < class_count; ++v) {
    double* block = blocks[static_cast<std::size_t>(v)].data();
    if (!problem.HasParameterBlock(block)) continue;  // unseen in training: nothing to fit
    auto* prior = new PriorCost(Prior{options.prior_weight, options.prior_weight * rms, blocks[static_cast<std::size_t>(v)]});
    priors.push_back(prior);
    problem.AddResidualBlock(prior, nullptr, block);
    problem.SetParameterLowerBound(block, 4, core::kMinDominanceAlpha);
    problem.SetParameterUpperBound(block, 4, core::kMaxDominanceAlpha);
    if (std::isfinite(min_log_rate)) {
      problem.SetParameterLowerBound(block, 2, min_log_rate);
      problem.SetParameterLowerBound(block, 3, min_log_rate);
    }
    problem.SetParameterLowerBound(block, 1, -kMaxLogMagnitude);
    problem.SetParameterUpperBound(block, 1, kMaxLogMagnitude);
    problem.SetParameterUpperBound(block, 2, kMaxLogRate);
    problem.SetParameterUpperBound(block, 3, kMaxLogRate);
  }
  const auto prior_cost = [&] {
    double c = 0.0;
    std::size_t i = 0;
    for (int v = 0; v < class_count; ++v) {
      const double* block = blocks[static_cast<std::size_t>(v)].data();
      if (problem.HasParameterBlock(const_cast<double*>(block))) c += priors[i++]->Cost(block);
    }
    return c;
  };

  EarlyStopping stopping(blocks, heldout, train_count, prior_cost, options, progress, fit);
  bool failed = false, no_convergence = false;
  std::string message;
  if (options.method == FitOptions::Method::kVariableProjection ||
      options.method == FitOptions::Method::kLevenbergMarquardtSchur) {
    VariableProjectionProblem reduced;
    reduced.train = &train;
    reduced.blocks = &blocks;
    for (int v = 0; v < class_count; ++v)
      if (problem.HasParameterBlock(blocks[static_cast<std::size_t>(v)].data())) reduced.live.push_back(v);
    reduced.centre = blocks;
    reduced.target_weight = options.prior_weight;
    reduced.shape_weight = options.prior_weight * rms;
    reduced.lower = {0.0, -kMaxLogMagnitude, min_log_rate, min_log_rate, core::kMinDominanceAlpha};
    reduced.upper = {0.0, kMaxLogMagnitude, kMaxLogRate, kMaxLogRate, core::kMaxDominanceAlpha};
    reduced.project_targets = options.method == FitOptions::Method::kVariableProjection;
    reduced.max_iterations = options.max_iterations;
    reduced.function_tolerance = options.function_tolerance;
    const VariableProjectionSummary summary = SolveByVariableProjection(reduced, stopping);
    failed = summary.termination == VariableProjectionSummary::Termination::kFailure;
    no_convergence = summary.termination == VariableProjectionSummary::Termination::kNoConvergence;
    message = summary.message;
  } else if (options.method == FitOptions::Method::kQuasiNewton) {
    std::vector<double*> order;
    for (auto& b : blocks)
      if (problem.HasParameterBlock(b.data())) order.push_back(b.data());
    auto* objective = new UnboundedObjective(problem, order, min_log_rate);
    std::vector<double> x = objective->FromBlocks();
    stopping.SetBeforeEach([objective, &x] { objective->ToBlocks(x.data()); });
    ceres::GradientProblem gradient_problem(objective);  // takes ownership
    ceres::GradientProblemSolver::Options solver;
    solver.line_search_direction_type = ceres::BFGS;
    solver.max_num_iterations = options.max_iterations;
    solver.function_tolerance = options.function_tolerance;
    solver.update_state_every_iteration = true;
    solver.callbacks.push_back(&stopping);
    solver.logging_type = ceres::SILENT;
    ceres::GradientProblemSolver::Summary summary;
    ceres::Solve(solver, gradient_problem, x.data(), &summary);
    failed = summary.termination_type == ceres::FAILURE;
    no_convergence = summary.termination_type == ceres::NO_CONVERGENCE;
    message = summary.message;
  } else {
    ceres::Solver::Options solver;
    solver.minimizer_type = ceres::TRUST_REGION;
    solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    // With one block per utterance each touches only its own classes' blocks, so the normal
    // equations are assembled block-sparse (about a third of the dense work for typical
    // sentences). The compressed block is one small dense row block; Ceres' JᵀJ of it is about
    // 2 % of a fit, so the solver type no longer matters much.
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver.max_num_iterations = options.max_iterations;
    solver.function_tolerance = options.function_tolerance;
    solver.num_threads = options.threads;
    solver.update_state_every_iteration = true;  // the callback reads the live parameters
    solver.callbacks.push_back(&stopping);
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    failed = summary.termination_type == ceres::FAILURE;
    no_convergence = summary.termination_type == ceres::NO_CONVERGENCE;
    message = summary.message;
  }

  blocks = stopping.best();
  fit.parameters = ToParameters(blocks);
  fit.stop_reason = stopping.stopped()
                        ? "early stopping: held-out error did not improve for " + std::to_string(options.patience) +
                              " iterations"
                        : no_convergence ? "iteration limit (" + std::to_string(options.max_iterations) + ")"
                                         : "converged: " + message;
  if (failed) throw Error("Cohen-Massaro fit failed: " + message);
  fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return fit;
}

}  // namespace facecap::train

#include "training/coarticulation_varpro.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace facecap::train {
namespace {

constexpr int kShape = kClassBlockSize - 1;  // the nonlinear entries of a block: log A, log θ, log φ, α

// One utterance's class order: local block b of its plan is live class `live[b]`.
struct UtteranceIndex {
  std::vector<int> live;
};

// Everything known at one point (d, T): T = T*(d) with projected targets.
struct Point {
  Eigen::VectorXd shape;     // 4 per live class
  Eigen::VectorXd targets;   // per live class
  std::vector<Eigen::MatrixXd> weights;  // per utterance: W (times × local classes)
  std::vector<std::vector<double>> factors;  // per utterance: EvaluateJacobianFactors' rows, block after block
  std::vector<Eigen::VectorXd> residuals;    // per utterance: z − y
  Eigen::MatrixXd normal;                    // A = WᵀW + λ_T²
  Eigen::VectorXd normal_rhs;                // b = Wᵀy + λ_T²·T₀: the targets' gradient is A·T − b
  double cost = std::numeric_limits<double>::infinity();
  bool finite = false;
};

class Reduced {
 public:
  explicit Reduced(const VariableProjectionProblem& p) : p_(p), classes_(static_cast<int>(p.live.size())) {
    std::vector<int> live_of(p.blocks->size(), -1);
    for (int c = 0; c < classes_; ++c) live_of[static_cast<std::size_t>(p.live[static_cast<std::size_t>(c)])] = c;
    for (const FitData& d : *p.train) {
      UtteranceIndex index;
      for (int v : d.plan->classes) {
        const int c = live_of[static_cast<std::size_t>(v)];
        FACECAP_CHECK(c >= 0);
        index.live.push_back(c);
      }
      utterances_.push_back(std::move(index));
    }
    centre_targets_.resize(classes_);
    centre_shape_.resize(kShape * classes_);
    lower_.resize(kShape * classes_);
    upper_.resize(kShape * classes_);
    for (int c = 0; c < classes_; ++c) {
      const auto& centre = p.centre[static_cast<std::size_t>(p.live[static_cast<std::size_t>(c)])];
      centre_targets_[c] = centre[0];
      for (int j = 0; j < kShape; ++j) {
        centre_shape_[kShape * c + j] = centre[static_cast<std::size_t>(j + 1)];
        lower_[kShape * c + j] = p.lower[static_cast<std::size_t>(j + 1)];
        upper_[kShape * c + j] = p.upper[static_cast<std::size_t>(j + 1)];
      }
    }
  }

  int classes() const { return classes_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }

  Eigen::VectorXd StartShape() const {
    Eigen::VectorXd shape(kShape * classes_);
    for (int c = 0; c < classes_; ++c)
      for (int j = 0; j < kShape; ++j)
        shape[kShape * c + j] = (*p_.blocks)[static_cast<std::size_t>(p_.live[static_cast<std::size_t>(c)])][static_cast<std::size_t>(j + 1)];
    return shape.cwiseMax(lower_).cwiseMin(upper_);
  }

  // W per utterance and the factors at point.shape, T* there when `solve_targets` (else
  // point.targets as they are), the residuals and the cost.
  void Evaluate(Point& point, bool solve_targets) const {
    const auto& train = *p_.train;
    point.weights.resize(train.size());
    point.factors.resize(train.size());
    point.residuals.resize(train.size());
    Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(classes_, classes_);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(classes_);
    std::vector<std::array<double, kClassBlockSize>> local;
    std::vector<const double*> pointers;
    std::vector<double*> factor_pointers;
    std::vector<double> values;
    for (std::size_t u = 0; u < train.size(); ++u) {
      const UtterancePlan& plan = *train[u].plan;
      const auto& live = utterances_[u].live;
      const auto times = static_cast<Eigen::Index>(plan.rows.size());
      const auto count = static_cast<Eigen::Index>(live.size());
      local.assign(live.size(), {});
      pointers.clear();
      for (std::size_t b = 0; b < live.size(); ++b) {
        for (int j = 0; j < kShape; ++j) local[b][static_cast<std::size_t>(j + 1)] = point.shape[kShape * live[b] + j];
        pointers.push_back(local[b].data());
      }
      auto& factors = point.factors[u];
      factors.resize(static_cast<std::size_t>(count * times * kClassBlockSize));
      factor_pointers.clear();
      for (Eigen::Index b = 0; b < count; ++b) factor_pointers.push_back(factors.data() + b * times * kClassBlockSize);
      values.resize(static_cast<std::size_t>(times));
      EvaluateJacobianFactors(plan, pointers.data(), values.data(), factor_pointers.data());
      Eigen::MatrixXd& w = point.weights[u];
      w.resize(times, count);
      for (Eigen::Index b = 0; b < count; ++b)
        for (Eigen::Index k = 0; k < times; ++k) w(k, b) = factor_pointers[static_cast<std::size_t>(b)][k * kClassBlockSize];
      const Eigen::Map<const Eigen::VectorXd> y(train[u].values.data(), times);
      const Eigen::MatrixXd wtw = w.transpose() * w;
      const Eigen::VectorXd wty = w.transpose() * y;
      for (Eigen::Index a = 0; a < count; ++a) {
        rhs[live[static_cast<std::size_t>(a)]] += wty[a];
        for (Eigen::Index b = 0; b < count; ++b) normal(live[static_cast<std::size_t>(a)], live[static_cast<std::size_t>(b)]) += wtw(a, b);
      }
    }
    // The target prior is the inner problem's ridge; a tiny extra one keeps a class that its
    // neighbours always out-dominate solvable when the prior weight is 0.
    const double ridge = p_.target_weight * p_.target_weight + 1e-12 * std::max(1.0, normal.diagonal().maxCoeff());
    normal.diagonal().array() += ridge;
    rhs += ridge * centre_targets_;
    if (solve_targets) point.targets = normal.ldlt().solve(rhs);
    point.normal = std::move(normal);
    point.normal_rhs = std::move(rhs);
    double cost = 0.0;
    for (std::size_t u = 0; u < train.size(); ++u) {
      const auto& live = utterances_[u].live;
      Eigen::VectorXd t_local(static_cast<Eigen::Index>(live.size()));
      for (std::size_t b = 0; b < live.size(); ++b) t_local[static_cast<Eigen::Index>(b)] = point.targets[live[b]];
      const Eigen::Map<const Eigen::VectorXd> y(train[u].values.data(), static_cast<Eigen::Index>(train[u].values.size()));
      point.residuals[u] = point.weights[u] * t_local - y;
      cost += 0.5 * point.residuals[u].squaredNorm();
    }
    cost += 0.5 * p_.target_weight * p_.target_weight * (point.targets - centre_targets_).squaredNorm();
    cost += 0.5 * p_.shape_weight * p_.shape_weight * (point.shape - centre_shape_).squaredNorm();
    point.cost = cost;
    point.finite = std::isfinite(cost) && point.targets.allFinite();
  }

  // The joint Gauss–Newton blocks at `point` besides A: D = (∂z/∂d)ᵀ∂z/∂d + λ_d², the cross block
  // C = Wᵀ ∂z/∂d, and the gradients in d and in T.
  struct Linear {
    Eigen::MatrixXd shape_shape, cross;
    Eigen::VectorXd shape_gradient, target_gradient;
  };
  void Linearise(const Point& point, Linear& out) const {
    const auto& train = *p_.train;
    const Eigen::Index n_shape = kShape * classes_;
    Eigen::MatrixXd& cross = out.cross;
    Eigen::MatrixXd& hessian = out.shape_shape;
    Eigen::VectorXd& gradient = out.shape_gradient;
    cross = Eigen::MatrixXd::Zero(classes_, n_shape);
    hessian = Eigen::MatrixXd::Zero(n_shape, n_shape);
    gradient = Eigen::VectorXd::Zero(n_shape);
    Eigen::MatrixXd jac;
    for (std::size_t u = 0; u < train.size(); ++u) {
      const auto& live = utterances_[u].live;
      const Eigen::MatrixXd& w = point.weights[u];
      const Eigen::Index times = w.rows(), count = w.cols();
      const double* factors = point.factors[u].data();
      // ∂z/∂d: (T_b − z_k) times the factor rows; z = r + y.
      const Eigen::Map<const Eigen::VectorXd> y(train[u].values.data(), times);
      const Eigen::VectorXd z = point.residuals[u] + y;
      jac.resize(times, kShape * count);
      for (Eigen::Index b = 0; b < count; ++b) {
        const double target = point.targets[live[static_cast<std::size_t>(b)]];
        const double* f = factors + b * times * kClassBlockSize;
        for (Eigen::Index k = 0; k < times; ++k)
          for (int j = 0; j < kShape; ++j) jac(k, kShape * b + j) = (target - z[k]) * f[k * kClassBlockSize + 1 + j];
      }
      Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(kShape * count, kShape * count);
      jtj.selfadjointView<Eigen::Lower>().rankUpdate(jac.transpose());
      const Eigen::MatrixXd wtj = w.transpose() * jac;
      const Eigen::VectorXd jtr = jac.transpose() * point.residuals[u];
      for (Eigen::Index b = 0; b < count; ++b) {
        const Eigen::Index gb = kShape * live[static_cast<std::size_t>(b)];
        gradient.segment<kShape>(gb) += jtr.segment<kShape>(kShape * b);
        for (Eigen::Index a = 0; a < count; ++a) {
          const Eigen::Index ga = kShape * live[static_cast<std::size_t>(a)];
          cross.block<1, kShape>(live[static_cast<std::size_t>(a)], gb) += wtj.block<1, kShape>(a, kShape * b);
          if (a < b) continue;  // the lower triangle of jtj: rows of a ≥ columns of b
          for (int i = 0; i < kShape; ++i)
            for (int j = 0; j < kShape; ++j) {
              const Eigen::Index row = kShape * a + i, col = kShape * b + j;
              const double v = row >= col ? jtj(row, col) : jtj(col, row);
              hessian(ga + i, gb + j) += v;
              if (a != b) hessian(gb + j, ga + i) += v;
            }
        }
      }
    }
    hessian.diagonal().array() += p_.shape_weight * p_.shape_weight;
    gradient += p_.shape_weight * p_.shape_weight * (point.shape - centre_shape_);
    out.target_gradient = point.normal * point.targets - point.normal_rhs;
  }

  void Store(const Point& point) const {
    for (int c = 0; c < classes_; ++c) {
      auto& block = (*p_.blocks)[static_cast<std::size_t>(p_.live[static_cast<std::size_t>(c)])];
      block[0] = point.targets[c];
      for (int j = 0; j < kShape; ++j) block[static_cast<std::size_t>(j + 1)] = point.shape[kShape * c + j];
    }
  }

 private:
  const VariableProjectionProblem& p_;
  int classes_;
  std::vector<UtteranceIndex> utterances_;
  Eigen::VectorXd centre_targets_, centre_shape_, lower_, upper_;
};

}  // namespace

VariableProjectionSummary SolveByVariableProjection(const VariableProjectionProblem& problem,
                                                    ceres::IterationCallback& callback) {
  FACECAP_CHECK(problem.train && problem.blocks && problem.centre.size() == problem.blocks->size());
  using Termination = VariableProjectionSummary::Termination;
  VariableProjectionSummary summary;
  const Reduced reduced(problem);
  const bool project = problem.project_targets;
  const Eigen::Index n = kShape * reduced.classes();
  Point current, trial;
  current.shape = reduced.StartShape();
  current.targets.resize(reduced.classes());
  for (int c = 0; c < reduced.classes(); ++c)
    current.targets[c] = (*problem.blocks)[static_cast<std::size_t>(problem.live[static_cast<std::size_t>(c)])][0];
  reduced.Evaluate(current, project);
  if (!current.finite) return {Termination::kFailure, "the cost is not finite at the start"};
  reduced.Store(current);
  ceres::IterationSummary iteration;
  iteration.iteration = 0;
  iteration.step_is_successful = true;
  iteration.cost = current.cost;
  if (callback(iteration) == ceres::SOLVER_TERMINATE_SUCCESSFULLY) return {Termination::kUserSuccess, "callback"};

  // Levenberg–Marquardt as Ceres runs it: damping μ·diag(JᵀJ) with the diagonal clamped to
  // [1e−6, 1e32], μ = 1 / trust-region radius starting at 1e−4, shrunk by max(1/3, 1 − (2ρ − 1)³)
  // after a successful step and grown by ν = 2, 4, 8, … after failures. With projected targets
  // the targets' block is not damped (they are re-solved exactly after the step).
  double mu = 1e-4, nu = 2.0;
  constexpr double kMinRelativeDecrease = 1e-3;
  Reduced::Linear linear;
  reduced.Linearise(current, linear);
  for (int it = 1; it <= problem.max_iterations; ++it) {
    const Eigen::VectorXd& gradient = linear.shape_gradient;
    // Variables at a bound that the gradient presses outward stay there for this step.
    std::vector<Eigen::Index> free;
    double largest_gradient = project ? 0.0 : linear.target_gradient.cwiseAbs().maxCoeff();
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool at_lower = current.shape[i] <= reduced.lower()[i] && gradient[i] > 0;
      const bool at_upper = current.shape[i] >= reduced.upper()[i] && gradient[i] < 0;
      if (at_lower || at_upper) continue;
      free.push_back(i);
      largest_gradient = std::max(largest_gradient, std::abs(gradient[i]));
    }
    if (largest_gradient <= 1e-10) {
      summary.termination = Termination::kConverged;
      summary.message = "gradient tolerance reached";
      return summary;
    }
    // The targets eliminated (Schur complement): (D_μ − Cᵀ A_μ⁻¹ C) δd = −g_d + Cᵀ A_μ⁻¹ g_T, then
    // δT = −A_μ⁻¹ (g_T + C δd); g_T = 0 with projected targets.
    const auto m = static_cast<Eigen::Index>(free.size());
    Eigen::MatrixXd targets_matrix = current.normal;
    if (!project) targets_matrix.diagonal() += mu * current.normal.diagonal().cwiseMax(1e-6).cwiseMin(1e32);
    const Eigen::LDLT<Eigen::MatrixXd> targets_factor(targets_matrix);
    Eigen::MatrixXd cross_free(reduced.classes(), m);
    Eigen::MatrixXd system(m, m);
    Eigen::VectorXd rhs(m);
    for (Eigen::Index a = 0; a < m; ++a) {
      const Eigen::Index fa = free[static_cast<std::size_t>(a)];
      cross_free.col(a) = linear.cross.col(fa);
      rhs[a] = -gradient[fa];
      for (Eigen::Index b = 0; b < m; ++b) system(a, b) = linear.shape_shape(fa, free[static_cast<std::size_t>(b)]);
    }
    system.diagonal() += mu * system.diagonal().cwiseMax(1e-6).cwiseMin(1e32);
    const Eigen::MatrixXd solved_cross = targets_factor.solve(cross_free);
    system -= cross_free.transpose() * solved_cross;
    if (!project) rhs += solved_cross.transpose() * linear.target_gradient;
    const Eigen::LLT<Eigen::MatrixXd> factor(0.5 * (system + system.transpose()));
    Eigen::VectorXd step = Eigen::VectorXd::Zero(n);
    bool solved = factor.info() == Eigen::Success;
    if (solved) {
      const Eigen::VectorXd free_step = factor.solve(rhs);
      for (Eigen::Index a = 0; a < m; ++a) step[free[static_cast<std::size_t>(a)]] = free_step[a];
      solved = free_step.allFinite();
    }
    bool success = false;
    double decrease = 0.0;
    if (solved) {
      trial.shape = (current.shape + step).cwiseMax(reduced.lower()).cwiseMin(reduced.upper());
      step = trial.shape - current.shape;
      const Eigen::VectorXd cross_step = linear.cross * step;
      const Eigen::VectorXd target_step = -targets_factor.solve(linear.target_gradient + cross_step);
      trial.targets = current.targets + target_step;
      // The joint quadratic model's decrease (with projected targets, the reduced model's).
      const double predicted =
          -(gradient.dot(step) + linear.target_gradient.dot(target_step) +
            0.5 * (target_step.dot(current.normal * target_step) + 2.0 * target_step.dot(cross_step) +
                   step.dot(linear.shape_shape * step)));
      if (predicted > 0) {
        reduced.Evaluate(trial, project);
        decrease = current.cost - trial.cost;
        const double rho = decrease / predicted;
        if (trial.finite && rho > kMinRelativeDecrease) {
          success = true;
          mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
          mu = std::max(mu, 1e-16);
          nu = 2.0;
        }
      }
    }
    if (!success) {
      mu *= nu;
      nu *= 2.0;
      if (mu > 1e32) {
        summary.termination = Termination::kConverged;
        summary.message = "no further decrease (damping past 1e32)";
        return summary;
      }
    } else {
      std::swap(current, trial);
      reduced.Store(current);
    }
    iteration.iteration = it;
    iteration.step_is_successful = success;
    iteration.cost = current.cost;
    if (callback(iteration) == ceres::SOLVER_TERMINATE_SUCCESSFULLY) {
      summary.termination = Termination::kUserSuccess;
      summary.message = "callback";
      return summary;
    }
    if (success) {
      if (std::abs(decrease) <= problem.function_tolerance * current.cost) {
        summary.termination = Termination::kConverged;
        summary.message = "function tolerance reached";
        return summary;
      }
      reduced.Linearise(current, linear);
    }
  }
  summary.termination = Termination::kNoConvergence;
  summary.message = "iteration limit";
  return summary;
}

}  // namespace facecap::train

#include "training/coarticulation_fit_problem.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

#include "core/articulation/cohen_massaro.h"

namespace facecap::train {
namespace {

// The prior as a residual block: weight·(p − centre), a constant diagonal Jacobian.
class ClassPriorCost final : public ceres::SizedCostFunction<kClassBlockSize, kClassBlockSize> {
 public:
  explicit ClassPriorCost(const ClassPrior& prior) : prior_(prior) {}
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    for (int k = 0; k < kClassBlockSize; ++k) r[k] = prior_.Weight(k) * (p[0][k] - prior_.centre[static_cast<std::size_t>(k)]);
    if (j && j[0]) {
      std::fill_n(j[0], kClassBlockSize * kClassBlockSize, 0.0);
      for (int row = 0; row < kClassBlockSize; ++row) j[0][row * kClassBlockSize + row] = prior_.Weight(row);
    }
    return true;
  }

 private:
  ClassPrior prior_;
};

std::vector<const double*> BlocksOf(const UtterancePlan& plan, const ClassBlocks& blocks) {
  std::vector<const double*> out;
  for (int v : plan.classes) out.push_back(blocks[static_cast<std::size_t>(v)].data());
  return out;
}

}  // namespace

double ClassPrior::Cost(const double* p) const {
  double c = 0.0;
  for (int j = 0; j < kClassBlockSize; ++j) {
    const double r = Weight(j) * (p[j] - centre[static_cast<std::size_t>(j)]);
    c += 0.5 * r * r;
  }
  return c;
}

FitProblem::FitProblem(const std::vector<FitData>& train, ClassBlocks& blocks, std::vector<std::optional<ClassPrior>> priors,
                       double min_log_rate, std::int64_t window_times)
    : train_(train), blocks_(blocks), priors_(std::move(priors)), min_log_rate_(min_log_rate), window_times_(window_times) {
  Rebuild();
}

FitProblem::~FitProblem() = default;

void FitProblem::Rebuild() {
  ceres::Problem::Options options;
  options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  auto problem = std::make_unique<ceres::Problem>(options);
  // The priors first: they make every class of the training utterances a parameter block, also
  // one whose segments no window lists at the moment (its data Jacobian there is zero).
  for (std::size_t v = 0; v < priors_.size(); ++v) {
    if (!priors_[v]) continue;
    double* block = blocks_[v].data();
    problem->AddResidualBlock(new ClassPriorCost(*priors_[v]), nullptr, block);
    problem->SetParameterLowerBound(block, 4, core::kMinDominanceAlpha);
    problem->SetParameterUpperBound(block, 4, core::kMaxDominanceAlpha);
    if (std::isfinite(min_log_rate_)) {
      problem->SetParameterLowerBound(block, 2, min_log_rate_);
      problem->SetParameterLowerBound(block, 3, min_log_rate_);
    }
  }
  std::vector<std::vector<PlanWindow>> windows;
  std::vector<std::vector<std::unique_ptr<UtterancePlan>>> parts;
  residual_blocks_ = 0;
  for (const FitData& d : train_) {
    const UtterancePlan& plan = *d.plan;
    const auto pointers = BlocksOf(plan, blocks_);
    windows.push_back(WindowsOf(plan, pointers.data(), window_times_, plan.negligible_log_weight + kWindowCutMargin));
    parts.emplace_back();
    for (const PlanWindow& w : windows.back()) {
      const bool whole = w.first_time == 0 && w.end_time == static_cast<std::int64_t>(plan.rows.size()) &&
                         w.first_segment == 0 && w.end_segment == plan.segments.size();
      const UtterancePlan* part = &plan;
      if (!whole) {
        parts.back().push_back(std::make_unique<UtterancePlan>(plan.Part(w.first_time, w.end_time, w.first_segment, w.end_segment)));
        part = parts.back().back().get();
      }
      std::vector<double*> classes;
      for (int v : part->classes) classes.push_back(blocks_[static_cast<std::size_t>(v)].data());
      problem->AddResidualBlock(new CohenMassaroUtteranceCost(part, d.values.data() + w.first_time), nullptr, classes);
      ++residual_blocks_;
    }
  }
  // The old problem's costs point at the old parts: it goes first.
  problem_ = std::move(problem);
  windows_ = std::move(windows);
  parts_ = std::move(parts);
  ++builds_;
}

bool FitProblem::Holds() const {
  for (std::size_t u = 0; u < train_.size(); ++u) {
    const auto pointers = BlocksOf(*train_[u].plan, blocks_);
    if (!WindowsHold(*train_[u].plan, pointers.data(), windows_[u])) return false;
  }
  return true;
}

double FitProblem::PriorCost() const {
  double c = 0.0;
  for (std::size_t v = 0; v < priors_.size(); ++v)
    if (priors_[v]) c += priors_[v]->Cost(blocks_[v].data());
  return c;
}

std::vector<double*> FitProblem::ParameterBlocks() const {
  std::vector<double*> out;
  for (std::size_t v = 0; v < priors_.size(); ++v)
    if (priors_[v]) out.push_back(blocks_[v].data());
  return out;
}

}  // namespace facecap::train

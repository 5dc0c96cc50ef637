#include "training/coarticulation_compressed.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "training/values_avx2.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace facecap::train {

CompressedUtterancesCost::CompressedUtterancesCost(const std::vector<FitData>& train, std::vector<int> live)
    : train_(train), live_(std::move(live)), n_(kClassBlockSize * static_cast<int>(live_.size())) {
  FACECAP_CHECK(std::is_sorted(live_.begin(), live_.end()));
  for (const FitData& d : train_) {
    std::vector<int> local;
    for (int v : d.plan->classes) {
      const auto it = std::lower_bound(live_.begin(), live_.end(), v);
      FACECAP_CHECK(it != live_.end() && *it == v);
      local.push_back(static_cast<int>(it - live_.begin()));
    }
    local_live_.push_back(std::move(local));
  }
  set_num_residuals(n_ + 1);
  for (std::size_t c = 0; c < live_.size(); ++c) mutable_parameter_block_sizes()->push_back(kClassBlockSize);
  point_.parameters.resize(static_cast<std::size_t>(n_));
}

bool CompressedUtterancesCost::Matches(double const* const* parameters) const {
  if (!point_.valid) return false;
  for (std::size_t c = 0; c < live_.size(); ++c)
    if (!std::equal(parameters[c], parameters[c] + kClassBlockSize, point_.parameters.data() + c * kClassBlockSize))
      return false;
  return true;
}

namespace {

void StorePoint(double const* const* parameters, std::size_t blocks, std::vector<double>& out) {
  for (std::size_t c = 0; c < blocks; ++c)
    std::copy(parameters[c], parameters[c] + kClassBlockSize, out.data() + c * kClassBlockSize);
}

// Per group of 4 columns of J (rows × stride, row-major), the rows [first, end) outside which the
// group is zero: a class's columns vanish wherever pruning dropped all its segments, and products
// of exact zeros add nothing, so the kernel skips them without changing a bit of the result.
void GroupRows(const double* j, std::int64_t rows, std::int64_t stride, std::vector<std::int64_t>& first,
               std::vector<std::int64_t>& end) {
  const std::int64_t groups = stride / 4;
  first.resize(static_cast<std::size_t>(groups));
  end.resize(static_cast<std::size_t>(groups));
  const auto zero = [&](std::int64_t k, std::int64_t g) {
    const double* q = j + k * stride + 4 * g;
    return q[0] == 0.0 && q[1] == 0.0 && q[2] == 0.0 && q[3] == 0.0;
  };
  // Inward from both ends: only the zero rows outside the range are read.
  for (std::int64_t g = 0; g < groups; ++g) {
    std::int64_t lo = 0, hi = rows;
    while (lo < rows && zero(lo, g)) ++lo;
    while (hi > lo && zero(hi - 1, g)) --hi;
    first[static_cast<std::size_t>(g)] = lo < hi ? lo : rows;
    end[static_cast<std::size_t>(g)] = lo < hi ? hi : 0;
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// The lower triangle of JᵀJ in tiles of 4 × 8 (four columns of J broadcast against eight) with
// AVX2 + FMA: out[i·width + j] for j ≤ i < width, over the rows where both column groups live.
__attribute__((target("avx2,fma"))) void NormalLowerAvx2(const double* j, std::int64_t stride, std::int64_t width,
                                                          const std::vector<std::int64_t>& first,
                                                          const std::vector<std::int64_t>& end, double* out) {
  for (std::int64_t i0 = 0; i0 < width; i0 += 4) {
    const auto gi = static_cast<std::size_t>(i0 / 4);
    for (std::int64_t j0 = 0; j0 <= i0; j0 += 8) {
      const auto gj = static_cast<std::size_t>(j0 / 4);
      const std::int64_t lo = std::max(first[gi], std::min(first[gj], first[gj + 1]));
      const std::int64_t hi = std::min(end[gi], std::max(end[gj], end[gj + 1]));
      __m256d acc[4][2];
      for (auto& r : acc) r[0] = r[1] = _mm256_setzero_pd();
      for (std::int64_t k = lo; k < hi; ++k) {
        const double* row = j + k * stride;
        const __m256d v0 = _mm256_loadu_pd(row + j0), v1 = _mm256_loadu_pd(row + j0 + 4);
        for (int r = 0; r < 4; ++r) {
          const __m256d b = _mm256_broadcast_sd(row + i0 + r);
          acc[r][0] = _mm256_fmadd_pd(b, v0, acc[r][0]);
          acc[r][1] = _mm256_fmadd_pd(b, v1, acc[r][1]);
        }
      }
      alignas(32) double tile[4][8];
      for (int r = 0; r < 4; ++r) {
        _mm256_store_pd(tile[r], acc[r][0]);
        _mm256_store_pd(tile[r] + 4, acc[r][1]);
      }
      for (std::int64_t i = i0; i < std::min(i0 + 4, width); ++i)
        for (std::int64_t c = j0; c < std::min({j0 + 8, i + 1, width}); ++c) out[i * width + c] = tile[i - i0][c - j0];
    }
  }
}
#endif

}  // namespace

void NormalMatrixLower(const double* j, std::int64_t rows, std::int64_t stride, std::int64_t width, double* out,
                       ValuesKernel kernel) {
  FACECAP_CHECK(stride % 8 == 0 && stride >= width);
  std::vector<std::int64_t> first, end;
  GroupRows(j, rows, stride, first, end);
#if defined(__x86_64__) && defined(__GNUC__)
  if (kernel == ValuesKernel::kAuto && avx2::Available()) return NormalLowerAvx2(j, stride, width, first, end, out);
#endif
  // Portable: Eigen's rank update over the rows where any column lives.
  std::int64_t lo = rows, hi = 0;
  for (std::size_t g = 0; g < first.size(); ++g) {
    lo = std::min(lo, first[g]);
    hi = std::max(hi, end[g]);
  }
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Map<RowMajorMatrix> lower(out, width, width);
  lower.setZero();
  if (hi <= lo) return;
  const Eigen::Map<const RowMajorMatrix, 0, Eigen::OuterStride<>> used(j + lo * stride, hi - lo, width,
                                                                         Eigen::OuterStride<>(stride));
  lower.selfadjointView<Eigen::Lower>().rankUpdate(used.transpose());
}

void CompressedUtterancesCost::EvaluateValues(double const* const* parameters) const {
  ++counts_.value_evaluations;
  StorePoint(parameters, live_.size(), point_.parameters);
  double sum = 0.0;
  std::vector<const double*> pointers;
  for (std::size_t u = 0; u < train_.size(); ++u) {
    const FitData& d = train_[u];
    pointers.clear();
    for (int c : local_live_[u]) pointers.push_back(parameters[c]);
    values_.resize(d.values.size());
    EvaluatePlan(*d.plan, pointers.data(), values_.data(), nullptr);
    for (std::size_t k = 0; k < values_.size(); ++k) sum += (values_[k] - d.values[k]) * (values_[k] - d.values[k]);
  }
  point_.valid = true;
  point_.linearised = false;
  point_.squared_norm = sum;
  point_.finite = std::isfinite(sum);
}

void CompressedUtterancesCost::Linearise(double const* const* parameters) const {
  ++counts_.jacobian_evaluations;
  StorePoint(parameters, live_.size(), point_.parameters);
  normal_.setZero(n_, n_);
  Eigen::VectorXd gradient = Eigen::VectorXd::Zero(n_);
  double sum = 0.0;
  std::vector<const double*> pointers;
  for (std::size_t u = 0; u < train_.size(); ++u) {
    const FitData& d = train_[u];
    const auto& local = local_live_[u];
    const auto times = static_cast<std::int64_t>(d.values.size());
    const auto blocks = static_cast<std::int64_t>(local.size());
    const std::int64_t width = kClassBlockSize * blocks;
    const std::int64_t stride = (width + 7) / 8 * 8;  // whole vectors of the kernel, padding zero
    pointers.clear();
    for (int c : local) pointers.push_back(parameters[c]);
    jacobian_.resize(static_cast<std::size_t>(times * stride));
    values_.resize(static_cast<std::size_t>(times));
    EvaluatePlanJacobianMatrix(*d.plan, pointers.data(), values_.data(), jacobian_.data(), stride);
    Eigen::Map<Eigen::VectorXd> residual(values_.data(), times);
    residual -= Eigen::Map<const Eigen::VectorXd>(d.values.data(), times);
    sum += residual.squaredNorm();
    // The utterance's JᵀJ (lower triangle) and Jᵀr, then added into the live classes' rows and
    // columns.
    const Eigen::Map<const RowMajorMatrix> jacobian(jacobian_.data(), times, stride);
    utterance_gradient_.noalias() = jacobian.transpose() * residual;
    utterance_normal_.setZero(width, width);  // the kernels set the lower triangle only
    NormalMatrixLower(jacobian_.data(), times, stride, width, utterance_normal_.data());
    // Local block order is the live order (both ascending by class), so the lower triangle maps
    // onto the lower triangle.
    for (std::int64_t a = 0; a < blocks; ++a) {
      const Eigen::Index ga = kClassBlockSize * local[static_cast<std::size_t>(a)];
      gradient.segment<kClassBlockSize>(ga) += utterance_gradient_.segment<kClassBlockSize>(kClassBlockSize * a);
      for (std::int64_t b = 0; b <= a; ++b) {
        const Eigen::Index gb = kClassBlockSize * local[static_cast<std::size_t>(b)];
        // Within the diagonal block only the lower triangle is set; the rest is never read.
        normal_.block<kClassBlockSize, kClassBlockSize>(ga, gb) +=
            utterance_normal_.block<kClassBlockSize, kClassBlockSize>(kClassBlockSize * a, kClassBlockSize * b);
      }
    }
  }
  point_.valid = true;
  point_.linearised = true;
  point_.squared_norm = sum;
  point_.finite = std::isfinite(sum) && gradient.allFinite() && normal_.allFinite();
  if (!point_.finite) return;
  // JᵀJ = Pᵀ L D Lᵀ P, so R = √D Lᵀ P and q = R⁻ᵀ Jᵀr = √D⁻¹ L⁻¹ P Jᵀr. Directions with D at
  // rounding level carry no residual (Jᵀr has no part along JᵀJ's null space): their rows are 0.
  const Eigen::LDLT<Eigen::MatrixXd, Eigen::Lower> factor(normal_);
  const Eigen::VectorXd d = factor.vectorD();
  const double tolerance = static_cast<double>(n_) * std::numeric_limits<double>::epsilon() *
                           std::max(d.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  Eigen::VectorXd y = factor.transpositionsP() * gradient;
  factor.matrixL().solveInPlace(y);
  Eigen::MatrixXd upper = factor.matrixU();  // Lᵀ, unit upper triangular
  point_.q.resize(n_);
  for (int i = 0; i < n_; ++i) {
    const double root = d[i] > tolerance ? std::sqrt(d[i]) : 0.0;
    point_.q[i] = root > 0 ? y[i] / root : 0.0;
    upper.row(i) *= root;
  }
  // √D Lᵀ P: Eigen's (matrix × transpositions) multiplies by Pᵀ, hence the transpose (the tests
  // check RᵀR = JᵀJ and Rᵀq = Jᵀr).
  point_.r_factor = upper * factor.transpositionsP().transpose();
  point_.rho = std::sqrt(std::max(0.0, sum - point_.q.squaredNorm()));
  point_.finite = point_.q.allFinite() && point_.r_factor.allFinite();
}

bool CompressedUtterancesCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  bool want_jacobians = false;
  if (jacobians)
    for (std::size_t c = 0; c < live_.size(); ++c) want_jacobians = want_jacobians || jacobians[c] != nullptr;
  if (!Matches(parameters) || (want_jacobians && !point_.linearised)) {
    if (want_jacobians)
      Linearise(parameters);
    else
      EvaluateValues(parameters);
  } else {
    ++counts_.reused;
  }
  if (!point_.finite) return false;  // tells Ceres to shrink the step
  if (point_.linearised) {
    std::copy(point_.q.data(), point_.q.data() + n_, residuals);
    residuals[n_] = point_.rho;
  } else {
    std::fill_n(residuals, n_, 0.0);
    residuals[n_] = std::sqrt(point_.squared_norm);
  }
  if (!jacobians) return true;
  for (std::size_t c = 0; c < live_.size(); ++c) {
    double* out = jacobians[c];
    if (!out) continue;
    for (int i = 0; i < n_; ++i)
      std::copy_n(point_.r_factor.data() + static_cast<std::ptrdiff_t>(i) * n_ + static_cast<std::ptrdiff_t>(c) * kClassBlockSize,
                  kClassBlockSize, out + static_cast<std::ptrdiff_t>(i) * kClassBlockSize);
    std::fill_n(out + static_cast<std::ptrdiff_t>(n_) * kClassBlockSize, kClassBlockSize, 0.0);
  }
  return true;
}

}  // namespace facecap::train

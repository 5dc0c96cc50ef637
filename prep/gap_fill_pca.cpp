// The gap filler's PCA: one model per gap over the marker and its donors, learnt on the frames of
// the window where all of them are usable, refitted without each validation gap's frames.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "prep/gap_fill_internal.h"

namespace facecap::prep::gap_internal {

namespace {

// Training frames: every frame of the window where `m` and all `donors` are usable.
std::vector<Index> TrainingFrames(const Data& d, int m, const std::vector<int>& donors, const Window& window) {
  std::vector<Index> frames;
  for (Index f = window.first; f < window.end; ++f) {
    if (!d.Usable(f, m)) continue;
    bool all = true;
    for (int j : donors)
      if (!d.Usable(f, j)) {
        all = false;
        break;
      }
    if (all) frames.push_back(f);
  }
  return frames;
}

}  // namespace

bool LocalPca::Prepare(const Data& d, const Gap& gap, const Window& window, int min_frames) {
  marker_ = gap.marker;
  donors_.clear();
  // Donors: markers usable over at least half of the gap (a donor missing at some gap frames is
  // still used at the others), ranked by how often they are usable with the marker in the window.
  std::vector<std::pair<Index, int>> candidates;  // (frames usable with the marker, marker)
  for (int j = 0; j < d.markers; ++j) {
    if (j == gap.marker) continue;
    Index in_gap = 0;
    for (Index f = gap.first; f < gap.end(); ++f) in_gap += d.Usable(f, j) ? 1 : 0;
    if (2 * in_gap < gap.count) continue;
    Index together = 0;
    for (Index f = window.first; f < window.end; ++f) together += d.Usable(f, gap.marker) && d.Usable(f, j) ? 1 : 0;
    if (together >= min_frames) candidates.emplace_back(together, j);
  }
  std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  for (const auto& candidate : candidates) donors_.push_back(candidate.second);
  // Drop the least available donors until the frames where all are usable suffice. Keeping donors
  // sorted by marker index keeps the model's columns in a fixed order.
  training_ = TrainingFrames(d, marker_, donors_, window);
  while (!donors_.empty() && static_cast<int>(training_.size()) < min_frames) {
    donors_.pop_back();
    training_ = TrainingFrames(d, marker_, donors_, window);
  }
  if (donors_.empty() || static_cast<int>(training_.size()) < min_frames) return false;
  std::sort(donors_.begin(), donors_.end());

  const Index dims = 3 * static_cast<Index>(1 + donors_.size());
  Eigen::MatrixXd rows(static_cast<Index>(training_.size()), dims);
  for (std::size_t i = 0; i < training_.size(); ++i) {
    const Index f = training_[i];
    rows.row(static_cast<Index>(i)).head<3>() = d.x.row(f).segment<3>(3 * marker_);
    for (std::size_t k = 0; k < donors_.size(); ++k)
      rows.row(static_cast<Index>(i)).segment<3>(3 + 3 * static_cast<Index>(k)) = d.x.row(f).segment<3>(3 * donors_[k]);
  }
  // Centre on the first frame before forming sums of products, so the downdate for a validation
  // gap subtracts small numbers (positions are hundreds of mm, movements a few).
  origin_ = rows.row(0).transpose();
  rows.rowwise() -= origin_.transpose();
  sum_ = rows.colwise().sum().transpose();
  sum_xx_ = rows.transpose() * rows;
  return true;
}

bool LocalPca::Fit(const Data& d, const Gap* leave_out) {
  const Index dims = sum_.size();
  Eigen::VectorXd sum = sum_;
  Eigen::MatrixXd sum_xx = sum_xx_;
  double n = static_cast<double>(training_.size());
  if (leave_out) {
    const auto begin = std::lower_bound(training_.begin(), training_.end(), leave_out->first);
    const auto end = std::lower_bound(training_.begin(), training_.end(), leave_out->end());
    Eigen::VectorXd row(dims);
    for (auto it = begin; it != end; ++it) {
      row.head<3>() = d.x.row(*it).segment<3>(3 * marker_).transpose();
      for (std::size_t k = 0; k < donors_.size(); ++k)
        row.segment<3>(3 + 3 * static_cast<Index>(k)) = d.x.row(*it).segment<3>(3 * donors_[k]).transpose();
      row -= origin_;
      sum -= row;
      sum_xx.noalias() -= row * row.transpose();
      n -= 1;
    }
  }
  if (n < 3) return false;
  fitted_frames_ = static_cast<int>(n);
  const Eigen::VectorXd centred_mean = sum / n;
  const Eigen::MatrixXd covariance = (sum_xx - n * centred_mean * centred_mean.transpose()) / (n - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(covariance);
  if (eig.info() != Eigen::Success) return false;
  // Eigen sorts ascending; keep them largest first.
  lambda_ = eig.eigenvalues().reverse().cwiseMax(0.0);
  if (!(lambda_.sum() > 0)) return false;
  v_ = eig.eigenvectors().rowwise().reverse();
  mean_ = centred_mean + origin_;
  systems_.clear();
  return true;
}

int LocalPca::ComponentsFor(double variance) const {
  const Index dims = lambda_.size();
  // The marker's own 3 coordinates are never observed at a gap frame, so more components than the
  // donors' coordinates (or the frames) cannot be determined from them.
  const Index max_k = std::max<Index>(1, std::min<Index>(dims - 3, fitted_frames_ - 1));
  const double total = lambda_.sum();
  Index k = 0;
  double cumulative = 0;
  while (k < max_k && cumulative < variance * total) cumulative += lambda_(k++);
  return static_cast<int>(std::clamp<Index>(k, 1, max_k));
}

bool LocalPca::Predict(const View& v, Index f, int k, Eigen::Vector3d& out) {
  std::vector<bool> missing(donors_.size());
  bool any = false;
  for (std::size_t i = 0; i < donors_.size(); ++i) {
    missing[i] = !v.Usable(f, donors_[i]);
    any = any || !missing[i];
  }
  if (!any) return false;
  const Index dims = lambda_.size();
  auto key = std::make_pair(k, missing);
  auto found = systems_.find(key);
  if (found == systems_.end()) {
    // Probabilistic PCA: z ~ N(0, Λ), noise σ² (the mean of the discarded eigenvalues, floored so
    // the system stays well conditioned when k components explain everything). The posterior mean
    // of z solves (VₒᵀVₒ + σ²Λ⁻¹) z = Vₒᵀ(xₒ − μₒ), and VₒᵀVₒ = I − (the unobserved rows' part).
    // Only the eigenvalues the frames can support count as discarded: with fewer frames than
    // dimensions the rest are zero by construction, and averaging them in would shrink σ² (and
    // the regularisation) exactly where the model has the least data.
    const Index rank = std::min<Index>(dims, fitted_frames_ - 1);
    const double discarded = k < rank ? lambda_.segment(k, rank - k).mean() : 0.0;
    const double sigma2 = std::max(discarded, 1e-9 * lambda_(0));
    Eigen::MatrixXd a = Eigen::MatrixXd::Identity(k, k);
    a.diagonal() += (sigma2 / lambda_.head(k).array().max(1e-12 * lambda_(0))).matrix();
    const auto unobserved = [&](Index row0) {
      const auto rows = v_.block(row0, 0, 3, k);
      a.noalias() -= rows.transpose() * rows;
    };
    unobserved(0);
    for (std::size_t i = 0; i < donors_.size(); ++i)
      if (missing[i]) unobserved(3 + 3 * static_cast<Index>(i));
    found = systems_.emplace(std::move(key), a.ldlt()).first;
  }
  Eigen::VectorXd b = Eigen::VectorXd::Zero(k);
  for (std::size_t i = 0; i < donors_.size(); ++i) {
    if (missing[i]) continue;
    const Index row0 = 3 + 3 * static_cast<Index>(i);
    b.noalias() += v_.block(row0, 0, 3, k).transpose() * (v.At(f, donors_[i]) - mean_.segment<3>(row0));
  }
  const Eigen::VectorXd z = found->second.solve(b);
  out = mean_.head<3>() + v_.block(0, 0, 3, k) * z;
  return out.allFinite();
}

bool LocalPca::FillGap(const View& v, const Gap& gap, int k, Fill& out) {
  const int m = gap.marker;
  const auto residual = [&](const std::vector<Index>& anchors, Eigen::Vector3d& mean) {
    mean.setZero();
    int used = 0;
    for (Index f : anchors) {
      Eigen::Vector3d predicted;
      if (!Predict(v, f, k, predicted)) continue;
      mean += v.At(f, m) - predicted;
      ++used;
    }
    if (used > 0) mean /= used;
    return used > 0;
  };
  Eigen::Vector3d before, after;
  const bool have_before = residual(AnchorsBefore(v, m, gap.first, kResidualAnchors), before);
  const bool have_after = residual(AnchorsAfter(v, m, gap.end(), kResidualAnchors), after);
  if (!have_before && !have_after) return false;
  if (!have_before) before = after;
  if (!have_after) after = before;
  out.setConstant(gap.count, 3, std::numeric_limits<double>::quiet_NaN());
  for (Index i = 0; i < gap.count; ++i) {
    Eigen::Vector3d predicted;
    if (!Predict(v, gap.first + i, k, predicted)) continue;  // e.g. a dropped frame: interpolated below
    const double w = static_cast<double>(i + 1) / static_cast<double>(gap.count + 1);
    out.row(i) = (predicted + (1 - w) * before + w * after).transpose();
  }
  return CompleteByInterpolation(v, gap, out);
}

}  // namespace facecap::prep::gap_internal

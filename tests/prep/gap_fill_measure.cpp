#include "tests/prep/gap_fill_measure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

namespace facecap::test {

using Eigen::Index;

Eigen::MatrixX3d PlainPcaFill(const core::Take& take, int marker, Index first, Index count, double variance) {
  const int markers = take.marker_count();
  const Index dims = 3 * markers;
  std::vector<Index> complete;
  for (Index f = 0; f < take.frame_count(); ++f) {
    bool all = true;
    for (int j = 0; j < markers && all; ++j) all = take.IsPresent(f, j);
    if (all) complete.push_back(f);
  }
  Eigen::MatrixX3d out(count, 3);
  if (complete.size() < 20) {
    // The method cannot run: PCHIP through 3 samples a side, as the filler's own PCHIP.
    std::vector<double> t, tq;
    std::vector<Index> anchors;
    for (Index f = first - 1; f >= 0 && anchors.size() < 3 && take.IsPresent(f, marker); --f) anchors.insert(anchors.begin(), f);
    const std::size_t before = anchors.size();
    for (Index f = first + count; f < take.frame_count() && anchors.size() < before + 3 && take.IsPresent(f, marker); ++f)
      anchors.push_back(f);
    for (Index f : anchors) t.push_back(static_cast<double>(f));
    for (Index i = 0; i < count; ++i) tq.push_back(static_cast<double>(first + i));
    for (int c = 0; c < 3; ++c) {
      std::vector<double> y;
      for (Index f : anchors) y.push_back(take.positions(f, 3 * marker + c));
      const auto v = prep::Pchip(t, y, tq);
      for (Index i = 0; i < count; ++i) out(i, c) = v[static_cast<std::size_t>(i)];
    }
    return out;
  }
  Eigen::MatrixXd x(static_cast<Index>(complete.size()), dims);
  for (std::size_t i = 0; i < complete.size(); ++i) x.row(static_cast<Index>(i)) = take.positions.row(complete[i]).cast<double>();
  const Eigen::RowVectorXd mean = x.colwise().mean();
  x.rowwise() -= mean;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig((x.transpose() * x) / static_cast<double>(x.rows() - 1));
  const Eigen::VectorXd lambda = eig.eigenvalues().reverse().cwiseMax(0.0);
  const Eigen::MatrixXd v = eig.eigenvectors().rowwise().reverse();
  Index k = 0;
  for (double sum = 0; k < dims - 3 && sum < variance * lambda.sum(); ++k) sum += lambda(k);
  k = std::max<Index>(k, 1);
  // Least-squares reconstruction of `marker` at frame f from the markers present there.
  const auto reconstruct = [&](Index f, Eigen::Vector3d& p) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(k, k);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(k);
    int observed = 0;
    for (int j = 0; j < markers; ++j) {
      if (j == marker || !take.IsPresent(f, j)) continue;
      const auto rows = v.block(3 * j, 0, 3, k);
      a += rows.transpose() * rows;
      b += rows.transpose() * (take.Position(f, j).cast<double>() - mean.segment<3>(3 * j).transpose());
      ++observed;
    }
    if (observed == 0) return false;
    p = mean.segment<3>(3 * marker).transpose() + v.block(3 * marker, 0, 3, k) * a.ldlt().solve(b);
    return p.allFinite();
  };
  Eigen::Vector3d p0, p1;
  const Index f0 = first - 1, f1 = first + count;
  const Eigen::Vector3d r0 = reconstruct(f0, p0) ? Eigen::Vector3d(take.Position(f0, marker).cast<double>() - p0)
                                                 : Eigen::Vector3d::Zero();
  const Eigen::Vector3d r1 = reconstruct(f1, p1) ? Eigen::Vector3d(take.Position(f1, marker).cast<double>() - p1)
                                                 : Eigen::Vector3d::Zero();
  std::vector<bool> have(static_cast<std::size_t>(count));
  for (Index i = 0; i < count; ++i) {
    Eigen::Vector3d p;
    const double w = static_cast<double>(i + 1) / static_cast<double>(count + 1);
    have[static_cast<std::size_t>(i)] = reconstruct(first + i, p);
    if (have[static_cast<std::size_t>(i)]) out.row(i) = (p + (1 - w) * r0 + w * r1).transpose();
  }
  // Frames with nothing present: linear between the nearest filled (or measured) neighbours.
  for (Index i = 0; i < count; ++i) {
    if (have[static_cast<std::size_t>(i)]) continue;
    Index a = i - 1, b = i + 1;
    while (a >= 0 && !have[static_cast<std::size_t>(a)]) --a;
    while (b < count && !have[static_cast<std::size_t>(b)]) ++b;
    const Eigen::Vector3d va = a >= 0 ? Eigen::Vector3d(out.row(a).transpose()) : take.Position(f0, marker).cast<double>();
    const Eigen::Vector3d vb = b < count ? Eigen::Vector3d(out.row(b).transpose()) : take.Position(f1, marker).cast<double>();
    const double w = static_cast<double>(i - a) / static_cast<double>(b - a);
    out.row(i) = ((1 - w) * va + w * vb).transpose();
  }
  return out;
}

const char* Name(FillKind kind) {
  switch (kind) {
    case FillKind::kNew: return "facecap auto";
    case FillKind::kPchip: return "PCHIP";
    case FillKind::kPca99: return "plain PCA 0.99";
    case FillKind::kPca999: return "plain PCA 0.999";
  }
  return "?";
}

double ErrorStats::Rmse() const { return samples > 0 ? std::sqrt(sum2 / static_cast<double>(samples)) : NAN; }
double ErrorStats::Median() const {
  if (trials.empty()) return NAN;
  std::vector<double> t = trials;
  std::nth_element(t.begin(), t.begin() + static_cast<long>(t.size() / 2), t.end());
  return t[t.size() / 2];
}
double ErrorStats::P90() const {
  if (trials.empty()) return NAN;
  std::vector<double> t = trials;
  const std::size_t i = std::min(t.size() - 1, static_cast<std::size_t>(0.9 * static_cast<double>(t.size())));
  std::nth_element(t.begin(), t.begin() + static_cast<long>(i), t.end());
  return t[i];
}

namespace {

void Score(const Eigen::MatrixX3d& fill, const Eigen::MatrixXd& truth, int marker, Index first, Index count,
           ErrorStats& stats) {
  double sum2 = 0;
  std::int64_t n = 0;
  for (Index i = 0; i < count; ++i) {
    const Eigen::Vector3d t = truth.row(first + i).segment<3>(3 * marker).transpose();
    if (!t.allFinite()) continue;
    const double e2 = (fill.row(i).transpose() - t).squaredNorm();
    EXPECT_TRUE(std::isfinite(e2)) << "frame " << first + i;
    sum2 += e2;
    ++n;
  }
  if (n == 0) return;
  stats.sum2 += sum2;
  stats.samples += n;
  stats.trials.push_back(std::sqrt(sum2 / static_cast<double>(n)));
}

}  // namespace

void RunTrial(const core::Take& damaged, const Eigen::MatrixXd& truth, int marker, Index first, Index count,
              double length_s, const prep::GapFillOptions& options, Measurement& out) {
  ++out.trials;
  const std::string& name = damaged.marker_names[static_cast<std::size_t>(marker)];
  // The whole missing run of the marker around the cut (dropped frames may lengthen it).
  Index gap_first = first, gap_end = first + count;
  while (gap_first > 0 && !damaged.IsPresent(gap_first - 1, marker)) --gap_first;
  while (gap_end < damaged.frame_count() && !damaged.IsPresent(gap_end, marker)) ++gap_end;
  for (FillKind kind : {FillKind::kNew, FillKind::kPchip}) {
    core::Take take = damaged;
    prep::GapFillOptions o = options;
    o.markers = {name};
    if (kind == FillKind::kPchip) o.method = prep::GapFillOptions::Method::kPchip;
    const prep::GapFillSummary summary = prep::FillTakeGaps(take, o, "trial");
    Eigen::MatrixX3d fill(count, 3);
    for (Index i = 0; i < count; ++i) {
      EXPECT_TRUE(take.IsPresent(first + i, marker)) << Name(kind) << " left " << name << " frame " << first + i;
      fill.row(i) = take.Position(first + i, marker).cast<double>().transpose();
    }
    Score(fill, truth, marker, first, count, out.table[{length_s, kind}]);
    if (kind != FillKind::kNew) continue;
    for (const prep::GapReport& r : summary.reports) {
      if (r.first != gap_first) continue;
      ++out.methods_chosen[r.method];
      if (r.validation_gaps == 0) continue;
      ++out.validated_gaps;
      if (!(r.validation_rmse_mm <= r.pchip_validation_rmse_mm + 1e-9)) ++out.validation_violations;
    }
  }
  Score(PlainPcaFill(damaged, marker, gap_first, gap_end - gap_first, 0.99).middleRows(first - gap_first, count), truth,
        marker, first, count, out.table[{length_s, FillKind::kPca99}]);
  Score(PlainPcaFill(damaged, marker, gap_first, gap_end - gap_first, 0.999).middleRows(first - gap_first, count), truth,
        marker, first, count, out.table[{length_s, FillKind::kPca999}]);
}

std::vector<Index> CleanStarts(const core::Take& take, int marker, Index count, Index margin) {
  std::vector<Index> starts;
  Index run = 0;  // present frames ending at f
  for (Index f = 0; f < take.frame_count(); ++f) {
    run = take.IsPresent(f, marker) ? run + 1 : 0;
    const Index s = f + 1 - margin - count;  // window [s − margin, f] fully present
    if (run >= count + 2 * margin && s - margin >= 0) starts.push_back(s);
  }
  return starts;
}

void PrintTable(const std::string& title, const Measurement& m) {
  std::printf("\n%s (%d trials; 3-D RMSE in mm: pooled / median / 90th percentile of trials)\n", title.c_str(), m.trials);
  std::printf("| gap | facecap auto | PCHIP | plain PCA 0.99 | plain PCA 0.999 |\n|---|---|---|---|---|\n");
  std::map<double, std::map<FillKind, const ErrorStats*>> rows;
  for (const auto& [key, stats] : m.table) rows[key.first][key.second] = &stats;
  for (const auto& [length, row] : rows) {
    std::printf("| %.2f s |", length);
    for (FillKind kind : {FillKind::kNew, FillKind::kPchip, FillKind::kPca99, FillKind::kPca999}) {
      const auto it = row.find(kind);
      if (it == row.end()) std::printf(" – |");
      else std::printf(" %.3f / %.3f / %.3f |", it->second->Rmse(), it->second->Median(), it->second->P90());
    }
    std::printf("\n");
  }
  std::printf("methods chosen:");
  for (const auto& [method, n] : m.methods_chosen) std::printf(" %s %d", method.empty() ? "(none)" : method.c_str(), n);
  std::printf("; gaps validated %d, chosen worse than PCHIP on validation: %d\n", m.validated_gaps, m.validation_violations);
}

}  // namespace facecap::test

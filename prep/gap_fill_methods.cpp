// The gap filler's methods that need no model: PCHIP, rigid-body and pattern fills, and what they
// share (anchors, the learning window, donor ranking). The PCA is gap_fill_pca.cpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "core/error.h"
#include "prep/gap_fill.h"
#include "prep/gap_fill_internal.h"

namespace facecap::prep {

namespace {

double Sign(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }

// Shape-preserving one-sided three-point end slope (Moler, "Numerical Computing with MATLAB").
double EndSlope(double h0, double h1, double d0, double d1) {
  double d = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
  if (Sign(d) != Sign(d0)) return 0.0;
  if (Sign(d0) != Sign(d1) && std::abs(d) > std::abs(3 * d0)) return 3 * d0;
  return d;
}

}  // namespace

std::vector<double> Pchip(std::span<const double> t, std::span<const double> y, std::span<const double> t_query) {
  FACECAP_CHECK(t.size() == y.size() && !t.empty());
  const std::size_t n = t.size();
  std::vector<double> out(t_query.size());
  if (n == 1) {
    std::fill(out.begin(), out.end(), y[0]);
    return out;
  }
  std::vector<double> h(n - 1), delta(n - 1), slope(n);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    h[k] = t[k + 1] - t[k];
    FACECAP_CHECK(h[k] > 0);
    delta[k] = (y[k + 1] - y[k]) / h[k];
  }
  if (n == 2) {
    slope[0] = slope[1] = delta[0];
  } else {
    for (std::size_t k = 1; k + 1 < n; ++k) {
      // Fritsch–Carlson: zero slope at local extrema, else the weighted harmonic mean of the secants,
      // which keeps every piece monotone between its data points.
      if (Sign(delta[k - 1]) * Sign(delta[k]) <= 0) {
        slope[k] = 0.0;
      } else {
        const double w1 = 2 * h[k] + h[k - 1], w2 = h[k] + 2 * h[k - 1];
        slope[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
      }
    }
    slope[0] = EndSlope(h[0], h[1], delta[0], delta[1]);
    slope[n - 1] = EndSlope(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
  }
  for (std::size_t q = 0; q < t_query.size(); ++q) {
    const double tq = t_query[q];
    // The piece holding tq (end pieces extrapolate).
    std::size_t k = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), tq) - t.begin());
    k = std::clamp<std::size_t>(k == 0 ? 0 : k - 1, 0, n - 2);
    const double s = (tq - t[k]) / h[k];
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    out[q] = h00 * y[k] + h10 * h[k] * slope[k] + h01 * y[k + 1] + h11 * h[k] * slope[k + 1];
  }
  return out;
}

namespace gap_internal {

Data Load(const core::Take& take) {
  Data d;
  d.frames = take.frame_count();
  d.markers = take.marker_count();
  d.x = take.positions.cast<double>();
  d.usable.resize(static_cast<std::size_t>(d.frames * d.markers));
  d.fillable.resize(d.usable.size());
  for (Index f = 0; f < d.frames; ++f)
    for (int m = 0; m < d.markers; ++m) {
      const bool present = take.IsPresent(f, m) && take.Position(f, m).allFinite();
      const bool invalid = (take.flags(f, m) & core::kInvalid) != 0;
      d.usable[static_cast<std::size_t>(f * d.markers + m)] = present && !invalid;
      d.fillable[static_cast<std::size_t>(f * d.markers + m)] = !present && !invalid;
    }
  return d;
}

std::vector<Index> AnchorsBefore(const View& v, int m, Index first, int count) {
  std::vector<Index> frames;
  for (Index f = first - 1; f >= 0 && static_cast<int>(frames.size()) < count && v.Usable(f, m); --f)
    frames.push_back(f);
  std::reverse(frames.begin(), frames.end());
  return frames;
}

std::vector<Index> AnchorsAfter(const View& v, int m, Index end, int count) {
  std::vector<Index> frames;
  for (Index f = end; f < v.frames() && static_cast<int>(frames.size()) < count && v.Usable(f, m); ++f)
    frames.push_back(f);
  return frames;
}

namespace {

// PCHIP through `points` (frame, value) per coordinate, evaluated at every frame of the gap whose
// row of `out` is NaN (all rows when `only_missing` is false).
void InterpolateRows(const std::vector<std::pair<Index, Eigen::Vector3d>>& points, const Gap& gap, bool only_missing,
                     Fill& out) {
  std::vector<double> t, y, tq;
  std::vector<Index> rows;
  for (Index i = 0; i < gap.count; ++i)
    if (!only_missing || !out.row(i).allFinite()) {
      tq.push_back(static_cast<double>(gap.first + i));
      rows.push_back(i);
    }
  for (const auto& point : points) t.push_back(static_cast<double>(point.first));
  for (int c = 0; c < 3; ++c) {
    y.clear();
    for (const auto& point : points) y.push_back(point.second(c));
    const auto values = Pchip(t, y, tq);
    for (std::size_t i = 0; i < rows.size(); ++i) out(rows[i], c) = values[i];
  }
}

}  // namespace

bool FillPchip(const View& v, const Gap& gap, Fill& out) {
  const auto before = AnchorsBefore(v, gap.marker, gap.first, kPchipAnchors);
  const auto after = AnchorsAfter(v, gap.marker, gap.end(), kPchipAnchors);
  if (before.empty() || after.empty()) return false;
  std::vector<std::pair<Index, Eigen::Vector3d>> points;
  for (Index f : before) points.emplace_back(f, v.At(f, gap.marker));
  for (Index f : after) points.emplace_back(f, v.At(f, gap.marker));
  out.resize(gap.count, 3);
  InterpolateRows(points, gap, false, out);
  return true;
}

bool CompleteByInterpolation(const View& v, const Gap& gap, Fill& pred) {
  Index predicted = 0;
  for (Index i = 0; i < gap.count; ++i) predicted += pred.row(i).allFinite() ? 1 : 0;
  if (predicted == gap.count) return true;
  if (2 * predicted < gap.count) return false;
  const auto before = AnchorsBefore(v, gap.marker, gap.first, kPchipAnchors);
  const auto after = AnchorsAfter(v, gap.marker, gap.end(), kPchipAnchors);
  if (before.empty() || after.empty()) return false;
  std::vector<std::pair<Index, Eigen::Vector3d>> points;
  for (Index f : before) points.emplace_back(f, v.At(f, gap.marker));
  for (Index i = 0; i < gap.count; ++i)
    if (pred.row(i).allFinite()) points.emplace_back(gap.first + i, pred.row(i).transpose());
  for (Index f : after) points.emplace_back(f, v.At(f, gap.marker));
  InterpolateRows(points, gap, true, pred);
  return true;
}

Window WindowAround(const Data& d, const Gap& gap, double rate_hz, double window_s) {
  const Index reach = std::max<Index>(static_cast<Index>(std::ceil(window_s * rate_hz)), 10 * gap.count);
  return {std::max<Index>(0, gap.first - reach), std::min<Index>(d.frames, gap.end() + reach)};
}

DonorRanking RankDonors(const Data& d, const Gap& gap, const Window& window) {
  const int m = gap.marker;
  const Index f0 = gap.first - 1, f1 = gap.end();
  struct Spread {
    int marker;
    double distance, offset;
  };
  std::vector<Spread> spreads;
  for (int j = 0; j < d.markers; ++j) {
    if (j == m || f0 < 0 || f1 >= d.frames || !d.Usable(f0, j) || !d.Usable(f1, j)) continue;
    // Welford-free: coordinates are in mm around a few hundred, double sums are ample.
    double n = 0, sum_d = 0, sum_d2 = 0;
    Eigen::Vector3d sum_o = Eigen::Vector3d::Zero();
    double sum_o2 = 0;
    for (Index f = window.first; f < window.end; ++f) {
      if (!d.Usable(f, m) || !d.Usable(f, j)) continue;
      const Eigen::Vector3d offset = d.At(f, m) - d.At(f, j);
      const double distance = offset.norm();
      n += 1;
      sum_d += distance;
      sum_d2 += distance * distance;
      sum_o += offset;
      sum_o2 += offset.squaredNorm();
    }
    if (n < 10) continue;
    spreads.push_back({j, std::max(0.0, sum_d2 / n - (sum_d / n) * (sum_d / n)),
                       std::max(0.0, sum_o2 / n - (sum_o / n).squaredNorm())});
  }
  DonorRanking ranking;
  std::sort(spreads.begin(), spreads.end(), [](const Spread& a, const Spread& b) { return a.distance < b.distance; });
  for (const Spread& s : spreads) ranking.rigid.push_back(s.marker);
  std::sort(spreads.begin(), spreads.end(), [](const Spread& a, const Spread& b) { return a.offset < b.offset; });
  for (const Spread& s : spreads) ranking.pattern.push_back(s.marker);
  return ranking;
}

namespace {

// The marker at `f` carried rigidly from `reference` by the donors usable at both frames.
bool CarryRigid(const View& v, int m, const std::vector<int>& donors, Index reference, Index f, Eigen::Vector3d& out) {
  Eigen::Matrix3Xd from(3, static_cast<Index>(donors.size())), to(3, static_cast<Index>(donors.size()));
  Index n = 0;
  for (int j : donors)
    if (v.Usable(reference, j) && v.Usable(f, j)) {
      from.col(n) = v.At(reference, j);
      to.col(n) = v.At(f, j);
      ++n;
    }
  if (n < 3) return false;
  const Eigen::Matrix4d to_from_from = Eigen::umeyama(from.leftCols(n), to.leftCols(n), false);
  out = to_from_from.topLeftCorner<3, 3>() * v.At(reference, m) + to_from_from.topRightCorner<3, 1>();
  return out.allFinite();
}

}  // namespace

bool FillRigid(const View& v, const Gap& gap, const std::vector<int>& donors, Fill& out) {
  const int m = gap.marker;
  const Index f0 = gap.first - 1, f1 = gap.end();
  if (donors.size() < 3 || f0 < 0 || f1 >= v.frames() || !v.Usable(f0, m) || !v.Usable(f1, m)) return false;
  out.setConstant(gap.count, 3, std::numeric_limits<double>::quiet_NaN());
  for (Index i = 0; i < gap.count; ++i) {
    const Index f = gap.first + i;
    Eigen::Vector3d from_before, from_after;
    const bool before = CarryRigid(v, m, donors, f0, f, from_before);
    const bool after = CarryRigid(v, m, donors, f1, f, from_after);
    const double w = static_cast<double>(i + 1) / static_cast<double>(gap.count + 1);
    if (before && after)
      out.row(i) = ((1 - w) * from_before + w * from_after).transpose();
    else if (before || after)
      out.row(i) = (before ? from_before : from_after).transpose();
  }
  return CompleteByInterpolation(v, gap, out);
}

bool FillPattern(const View& v, const Gap& gap, int donor, Fill& out) {
  const int m = gap.marker;
  const Index f0 = gap.first - 1, f1 = gap.end();
  if (f0 < 0 || f1 >= v.frames() || !v.Usable(f0, m) || !v.Usable(f1, m) || !v.Usable(f0, donor) ||
      !v.Usable(f1, donor))
    return false;
  const Eigen::Vector3d offset0 = v.At(f0, m) - v.At(f0, donor), offset1 = v.At(f1, m) - v.At(f1, donor);
  out.setConstant(gap.count, 3, std::numeric_limits<double>::quiet_NaN());
  for (Index i = 0; i < gap.count; ++i) {
    const Index f = gap.first + i;
    if (!v.Usable(f, donor)) continue;
    const double w = static_cast<double>(i + 1) / static_cast<double>(gap.count + 1);
    out.row(i) = (v.At(f, donor) + (1 - w) * offset0 + w * offset1).transpose();
  }
  return CompleteByInterpolation(v, gap, out);
}

}  // namespace gap_internal
}  // namespace facecap::prep

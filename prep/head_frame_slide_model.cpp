#include "prep/head_frame_slide_model.h"
#include "prep/median.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace facecap::prep::detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Fewest samples of an anchor over the take before its position is a parameter of the fit.
constexpr std::int64_t kMinAnchorSamples = 30;
// Samples further than this many of their point's σ from the model count less (Huber): a spike or
// an anchor's own brief movement must not pull a frame's pose.
constexpr double kHuberSigmas = 3.0;
// An anchor's samples are left out where its coupling to the brows' rise moves it by more than
// this many σ of the tracker noise from where it sits at the take's median rise (1 σ, ≈ 0.2 mm
// here; 0.4 mm left the brows in more frames and measured worse, docs/head-frame.md).
constexpr double kCoupledMotionSigmas = 1.0;
// Anchors start at twice the tracker noise: they hold still relative to the skull, not perfectly.
constexpr double kInitialAnchorSigmaFactor = 2.0;
// Ridge on the gains, in frames' worth of unit displacement at the tracker noise: keeps a gain
// whose drivers never move (a neutral take's quiet brows) at zero instead of free.
constexpr double kGainRidgeFrames = 1.0;

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

Eigen::Matrix3d PoseRotation(const Eigen::MatrixXd& pose, Eigen::Index f) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = pose(f, 3 * i + j);
  return r;
}

// Lab positions of one marker column (NaN where missing, invalid or not wanted).
Eigen::MatrixXd Track(const core::Take& lab, int column, const Eigen::MatrixXd& pose) {
  Eigen::MatrixXd track = Eigen::MatrixXd::Constant(lab.frame_count(), 3, kNaN);
  if (column < 0) return track;
  for (Eigen::Index f = 0; f < lab.frame_count(); ++f) {
    if (std::isnan(pose(f, 0)) || !lab.IsPresent(f, column) || (lab.flags(f, column) & core::kInvalid)) continue;
    const Eigen::Vector3d p = lab.Position(f, column).cast<double>();
    if (p.allFinite()) track.row(f) = p.transpose();
  }
  return track;
}

double Median(std::vector<double> values) { return UpperMedian(std::move(values), 0.0); }

double StandardDeviation(const std::vector<double>& values) {
  if (values.size() < 2) return 0.0;
  double sum = 0.0, squares = 0.0;
  for (double v : values) {
    sum += v;
    squares += v * v;
  }
  const double n = static_cast<double>(values.size());
  return std::sqrt(std::max(0.0, squares / n - (sum / n) * (sum / n)));
}

// How far (mm per mm) a marker's head-frame position at the incoming pose follows the drivers'
// rise: the length of the least-squares slope of its position on the rise (0 when too few frames
// hold both, or the rise does not vary).
double RiseCoupling(const Eigen::MatrixXd& track, const Eigen::MatrixXd& pose, const Eigen::VectorXd& rise) {
  double count = 0.0, sum_x = 0.0, sum_xx = 0.0;
  Eigen::Vector3d sum_h = Eigen::Vector3d::Zero(), sum_xh = Eigen::Vector3d::Zero();
  for (Eigen::Index f = 0; f < track.rows(); ++f) {
    if (!track.row(f).allFinite() || !std::isfinite(rise[f])) continue;
    const Eigen::Vector3d h = PoseRotation(pose, f).transpose() * (track.row(f) - pose.block<1, 3>(f, 9)).transpose();
    count += 1;
    sum_x += rise[f];
    sum_xx += rise[f] * rise[f];
    sum_h += h;
    sum_xh += rise[f] * h;
  }
  if (count < kMinAnchorSamples) return 0.0;
  const double variance = sum_xx / count - (sum_x / count) * (sum_x / count);
  if (!(variance > 1e-12)) return 0.0;
  return ((sum_xh / count - (sum_x / count) * sum_h / count) / variance).norm();
}

Eigen::Matrix<double, kSlideFeatures, 1> Features(const Eigen::Vector3d& d) {
  Eigen::Matrix<double, kSlideFeatures, 1> phi;
  phi << std::max(d.y(), 0.0), std::min(d.y(), 0.0), d.x();
  return phi;
}

}  // namespace

SlideModelReport FitSlideModel(const SlideModelInput& input, const SlideModelOptions& options) {
  const core::Take& lab = *input.lab;
  const core::MarkerLayout& layout = *input.layout;
  Eigen::MatrixXd& pose = *input.pose;
  const Eigen::Index frames = lab.frame_count();
  const int n = static_cast<int>(input.reference_columns.size());
  SlideModelReport report;
  const double sigma = input.coordinate_noise_mm;
  if (!(sigma > 0) || n < 2) return report;

  // Points: references first, then the anchors with enough samples.
  std::vector<Eigen::MatrixXd> tracks;
  for (int i = 0; i < n; ++i) {
    Eigen::MatrixXd track = Track(lab, input.reference_columns[static_cast<std::size_t>(i)], pose);
    for (Eigen::Index f = 0; f < frames; ++f)
      if (!(*input.accepted)(f, i)) track.row(f).setConstant(kNaN);
    tracks.push_back(std::move(track));
  }
  // Drivers: the facial markers nearest to each reference in the layout, within
  // driver_max_distance_mm.
  // Skin slides with the muscles under it; an ear has no facial marker that near, and fitting its
  // small jaw-driven slide from markers 6 cm away added more noise than it took out (measured).
  struct Driver {
    Eigen::MatrixXd track;
    Eigen::Vector3d neutral;
  };
  std::vector<std::vector<Driver>> drivers(static_cast<std::size_t>(n));
  report.drivers.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> by_distance;
    for (int m : layout.IndicesWithRole(core::MarkerRole::kFacial)) {
      const auto& marker = layout.markers[static_cast<std::size_t>(m)];
      if (!marker.neutral_mm || lab.FindMarker(marker.name) < 0) continue;
      by_distance.emplace_back((*marker.neutral_mm - input.reference_neutral[static_cast<std::size_t>(i)]).norm(), m);
    }
    std::sort(by_distance.begin(), by_distance.end());
    for (int k = 0; k < options.drivers && k < static_cast<int>(by_distance.size()) &&
                    by_distance[static_cast<std::size_t>(k)].first <= options.driver_max_distance_mm;
         ++k) {
      const auto& marker = layout.markers[static_cast<std::size_t>(by_distance[static_cast<std::size_t>(k)].second)];
      drivers[static_cast<std::size_t>(i)].push_back({Track(lab, lab.FindMarker(marker.name), pose), *marker.neutral_mm});
      report.drivers[static_cast<std::size_t>(i)].push_back(marker.name);
    }
  }

  // An anchor that moves with the brows is no anchor while it moves. The refits' stillness test
  // (distances to two references) passes a brow, whose distance to the forehead reference above it
  // holds as both rise, and a nostril or cheek that a frown or a raise carries across the line to
  // the ears. Held at one position per take, such an anchor pulled the pose into the slide and
  // the gains below the skin's (realistic actor, brows as anchors: 1.60 x the rigid-reference
  // bound during brow activity on seed 1's test session). So each anchor's head-frame position at
  // the incoming pose is regressed on the drivers' mean rise; where that coupling moves it by more
  // than the tracker noise from where it sits at the take's median rise, its samples are left out
  // (where the brows are near that rest it still holds the pose: a brow that sits still is as good
  // an anchor as any).
  Eigen::VectorXd rise = Eigen::VectorXd::Constant(frames, kNaN);
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (std::isnan(pose(f, 0))) continue;
    const Eigen::Matrix3d rt = PoseRotation(pose, f).transpose();
    const Eigen::Vector3d t = pose.block<1, 3>(f, 9).transpose();
    double sum = 0.0;
    int seen = 0;
    for (const auto& reference_drivers : drivers)
      for (const Driver& d : reference_drivers) {
        if (!d.track.row(f).allFinite()) continue;
        sum += (rt * (d.track.row(f).transpose() - t) - d.neutral).y();
        ++seen;
      }
    if (seen > 0) rise[f] = sum / seen;
  }
  std::vector<double> finite_rise;
  for (Eigen::Index f = 0; f < frames; ++f)
    if (std::isfinite(rise[f])) finite_rise.push_back(rise[f]);
  const double rest_rise = Median(finite_rise);
  for (const std::string& name : input.anchors) {
    Eigen::MatrixXd track = Track(lab, lab.FindMarker(name), pose);
    const double coupling = RiseCoupling(track, pose, rise);
    if (coupling * StandardDeviation(finite_rise) > kCoupledMotionSigmas * sigma) {
      std::int64_t left_out = 0;
      for (Eigen::Index f = 0; f < frames; ++f)
        if (track.row(f).allFinite() && !(coupling * std::abs(rise[f] - rest_rise) <= kCoupledMotionSigmas * sigma)) {
          track.row(f).setConstant(kNaN);
          ++left_out;
        }
      report.coupled_anchors.push_back({name, coupling, left_out});
    }
    if (track.col(0).array().isFinite().count() < kMinAnchorSamples) continue;
    report.anchors.push_back(name);
    tracks.push_back(std::move(track));
  }
  const int anchors = static_cast<int>(report.anchors.size());
  // Two anchors at least: one nose tip does not separate a tangential slide from a nod robustly.
  if (anchors < 2) return report;
  const int points = n + anchors;

  // Parameters: per reference its gain (row-major 3 × kSlideFeatures), then per anchor its
  // head-frame position (started at its median under the incoming pose).
  constexpr int gain_size = 3 * kSlideFeatures;
  const Eigen::Index parameters = static_cast<Eigen::Index>(n * gain_size + 3 * anchors);
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(parameters);
  for (int a = 0; a < anchors; ++a) {
    std::vector<double> axis[3];
    for (Eigen::Index f = 0; f < frames; ++f) {
      if (!tracks[n + a].row(f).allFinite()) continue;
      const Eigen::Vector3d h = PoseRotation(pose, f).transpose() * (tracks[n + a].row(f) - pose.block<1, 3>(f, 9)).transpose();
      for (int k = 0; k < 3; ++k) axis[k].push_back(h[k]);
    }
    for (int k = 0; k < 3; ++k) {
      auto middle = axis[k].begin() + static_cast<std::ptrdiff_t>(axis[k].size() / 2);
      std::nth_element(axis[k].begin(), middle, axis[k].end());
      theta[n * gain_size + 3 * a + k] = *middle;
    }
  }
  std::vector<double> point_sigma(static_cast<std::size_t>(points), sigma);
  for (int a = 0; a < anchors; ++a) point_sigma[static_cast<std::size_t>(n + a)] = kInitialAnchorSigmaFactor * sigma;
  const double ridge = kGainRidgeFrames / (sigma * sigma);
  // Gains held at given values are pinned by a ridge far stronger than any take's information.
  const bool given = input.given_gains.size() == static_cast<std::size_t>(n);
  Eigen::VectorXd prior = Eigen::VectorXd::Zero(n * gain_size);
  if (given)
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < kSlideFeatures; ++j) prior[i * gain_size + k * kSlideFeatures + j] = input.given_gains[static_cast<std::size_t>(i)](k, j);
  theta.head(n * gain_size) = prior;
  const double gain_ridge = given ? 1e12 * ridge : ridge;
  Eigen::MatrixXd last_reduced;

  std::vector<Eigen::Index> fitted;  // frames with enough points for a pose
  Eigen::MatrixXd phi = Eigen::MatrixXd::Constant(frames, n * kSlideFeatures, kNaN);
  const auto Gain = [&](int i) {
    SlideGain g;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < kSlideFeatures; ++j) g(k, j) = theta[i * gain_size + k * kSlideFeatures + j];
    return g;
  };
  // One frame's observations at the current state: point index, head-frame position, residual.
  struct Observation {
    int point;
    Eigen::Vector3d head, residual;
  };
  const auto Observe = [&](Eigen::Index f, std::vector<Observation>& out) {
    out.clear();
    const Eigen::Matrix3d rt = PoseRotation(pose, f).transpose();
    const Eigen::Vector3d t = pose.block<1, 3>(f, 9).transpose();
    for (int p = 0; p < points; ++p) {
      if (!tracks[p].row(f).allFinite()) continue;
      const Eigen::Vector3d h = rt * (tracks[p].row(f).transpose() - t);
      Eigen::Vector3d model;
      if (p < n) {
        const auto features = phi.block<1, kSlideFeatures>(f, p * kSlideFeatures).transpose();
        if (!features.allFinite()) continue;  // no driver seen: the slide is unknown in this frame
        model = input.reference_neutral[static_cast<std::size_t>(p)] + Gain(p) * features;
      } else {
        model = theta.segment<3>(n * gain_size + 3 * (p - n));
      }
      out.push_back({p, h, h - model});
    }
  };

  std::vector<Observation> observations;
  std::vector<Mat6> u_inverse(static_cast<std::size_t>(frames));
  std::vector<Vec6> gradient(static_cast<std::size_t>(frames));
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> coupling(static_cast<std::size_t>(frames));
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    // The drivers' displacement at the current pose.
    for (Eigen::Index f = 0; f < frames; ++f) {
      if (std::isnan(pose(f, 0))) continue;
      const Eigen::Matrix3d rt = PoseRotation(pose, f).transpose();
      const Eigen::Vector3d t = pose.block<1, 3>(f, 9).transpose();
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        int seen = 0;
        for (const Driver& d : drivers[static_cast<std::size_t>(i)]) {
          if (!d.track.row(f).allFinite()) continue;
          sum += rt * (d.track.row(f).transpose() - t) - d.neutral;
          ++seen;
        }
        // No driver seen: the slide is unknown in this frame (NaN), unless the reference has no
        // drivers at all (it is modelled rigid).
        const Eigen::Matrix<double, kSlideFeatures, 1> features =
            seen > 0 ? Features(sum / seen)
                     : Eigen::Matrix<double, kSlideFeatures, 1>::Constant(drivers[static_cast<std::size_t>(i)].empty() ? 0.0 : kNaN);
        phi.block<1, kSlideFeatures>(f, i * kSlideFeatures) = features.transpose();
      }
    }
    // Each point's σ from its residuals at the previous state (a reference the model misses, an
    // anchor that moves a little, count for less).
    if (iteration > 0) {
      std::vector<double> sum(static_cast<std::size_t>(points), 0.0);
      std::vector<std::int64_t> count(static_cast<std::size_t>(points), 0);
      for (Eigen::Index f : fitted) {
        Observe(f, observations);
        for (const auto& o : observations) {
          sum[static_cast<std::size_t>(o.point)] += o.residual.squaredNorm();
          count[static_cast<std::size_t>(o.point)] += 3;
        }
      }
      for (int p = 0; p < points; ++p)
        if (count[static_cast<std::size_t>(p)] > 0)
          point_sigma[static_cast<std::size_t>(p)] =
              std::max(sigma, std::sqrt(sum[static_cast<std::size_t>(p)] / static_cast<double>(count[static_cast<std::size_t>(p)])));
    }

    // Normal equations, every frame's pose correction (rotation vector ω in the head frame, then
    // translation τ in the head frame) eliminated: h' ≈ h + [h]×ω − τ.
    Eigen::MatrixXd reduced = Eigen::MatrixXd::Zero(parameters, parameters);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(parameters);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < gain_size; ++k) {
        // A reference without drivers keeps a rigid model: its gain is pinned at zero.
        const double r_i = drivers[static_cast<std::size_t>(i)].empty() ? 1e12 * ridge : gain_ridge;
        reduced(i * gain_size + k, i * gain_size + k) += r_i;
        rhs[i * gain_size + k] -= r_i * (theta[i * gain_size + k] - prior[i * gain_size + k]);
      }
    fitted.clear();
    for (Eigen::Index f = 0; f < frames; ++f) {
      if (std::isnan(pose(f, 0))) continue;
      Observe(f, observations);
      const auto references = std::count_if(observations.begin(), observations.end(), [&](const Observation& o) { return o.point < n; });
      if (references < 2 || observations.size() < 3) continue;
      Mat6 u = Mat6::Zero();
      Vec6 g = Vec6::Zero();
      Eigen::Matrix<double, 6, Eigen::Dynamic> w = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, parameters);
      for (const auto& o : observations) {
        const double s = point_sigma[static_cast<std::size_t>(o.point)];
        const double size = o.residual.norm();
        const double weight = std::min(1.0, kHuberSigmas * s / std::max(size, 1e-12)) / (s * s);
        Eigen::Matrix<double, 3, 6> j;
        j << Skew(o.head), -Eigen::Matrix3d::Identity();  // h × ω = Skew(h)·ω
        u += weight * j.transpose() * j;
        g += weight * j.transpose() * o.residual;
        // ∂residual/∂θ: −φᵀ per axis for a reference's gain row, −I for an anchor's position.
        if (o.point < n) {
          const auto features = phi.block<1, kSlideFeatures>(f, o.point * kSlideFeatures);
          const Eigen::Index base = o.point * gain_size;
          for (int k = 0; k < 3; ++k) {
            const Eigen::Index at = base + k * kSlideFeatures;
            w.middleCols(at, kSlideFeatures) -= weight * j.row(k).transpose() * features;
            reduced.block(at, at, kSlideFeatures, kSlideFeatures) += weight * features.transpose() * features;
            rhs.segment(at, kSlideFeatures) += weight * features.transpose() * o.residual[k];
          }
        } else {
          const Eigen::Index at = n * gain_size + 3 * (o.point - n);
          w.middleCols(at, 3) -= weight * j.transpose();
          reduced.block(at, at, 3, 3) += weight * Eigen::Matrix3d::Identity();
          rhs.segment(at, 3) += weight * o.residual;
        }
      }
      const Eigen::LDLT<Mat6> solver(u);
      if (solver.info() != Eigen::Success || !(solver.vectorD().minCoeff() > 1e-9 * solver.vectorD().maxCoeff())) continue;
      const Mat6 inverse = solver.solve(Mat6::Identity());
      reduced -= w.transpose() * inverse * w;
      rhs += w.transpose() * inverse * g;
      u_inverse[static_cast<std::size_t>(f)] = inverse;
      gradient[static_cast<std::size_t>(f)] = g;
      coupling[static_cast<std::size_t>(f)] = std::move(w);
      fitted.push_back(f);
    }
    if (fitted.empty()) return report;
    // Normal equations of Σ w‖e + J·dx + K·dθ‖²: the θ block's right-hand side is −Kᵀe, which
    // the loop accumulated as +φ·e (K = −φᵀ, −I); the frames' elimination adds Wᵀ U⁻¹ g.
    last_reduced = reduced;
    const Eigen::VectorXd step = reduced.ldlt().solve(rhs);
    if (!step.allFinite()) return report;
    theta += step;
    for (Eigen::Index f : fitted) {
      const Vec6 dx = -u_inverse[static_cast<std::size_t>(f)] *
                      (gradient[static_cast<std::size_t>(f)] + coupling[static_cast<std::size_t>(f)] * step);
      const Eigen::Matrix3d r = PoseRotation(pose, f);
      const Eigen::Vector3d omega = dx.head<3>();
      const double angle = omega.norm();
      const Eigen::Matrix3d delta = angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
      const Eigen::Matrix3d updated = r * delta;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) pose(f, 3 * a + b) = updated(a, b);
      pose.block<1, 3>(f, 9) += (r * dx.tail<3>()).transpose();
    }
    report.iterations = iteration + 1;
  }

  report.fitted = true;
  report.frames = static_cast<std::int64_t>(fitted.size());
  report.slide_rms_mm.assign(static_cast<std::size_t>(n), 0.0);
  std::vector<std::int64_t> slide_count(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    report.gains.push_back(Gain(i));
    Eigen::Matrix<double, 3 * kSlideFeatures, 3 * kSlideFeatures> information = last_reduced.block<gain_size, gain_size>(i * gain_size, i * gain_size);
    if (given || drivers[static_cast<std::size_t>(i)].empty()) information.setZero();  // nothing learned here
    else information.diagonal().array() -= ridge;
    report.gain_information.push_back(information);
  }
  for (Eigen::Index f : fitted) {
    Observe(f, observations);
    double sum = 0.0;
    int references = 0;
    for (const auto& o : observations) {
      if (o.point >= n) continue;
      sum += o.residual.squaredNorm();
      ++references;
      const auto features = phi.block<1, kSlideFeatures>(f, o.point * kSlideFeatures).transpose();
      report.slide_rms_mm[static_cast<std::size_t>(o.point)] += (report.gains[static_cast<std::size_t>(o.point)] * features).squaredNorm();
      ++slide_count[static_cast<std::size_t>(o.point)];
    }
    if (input.residual_mm && references > 0) (*input.residual_mm)[static_cast<std::size_t>(f)] = std::sqrt(sum / references);
  }
  for (int i = 0; i < n; ++i)
    if (slide_count[static_cast<std::size_t>(i)] > 0)
      report.slide_rms_mm[static_cast<std::size_t>(i)] =
          std::sqrt(report.slide_rms_mm[static_cast<std::size_t>(i)] / static_cast<double>(slide_count[static_cast<std::size_t>(i)]));
  return report;
}

}  // namespace facecap::prep::detail

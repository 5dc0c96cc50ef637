#include "prep/head_frame_slide.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include "prep/head_frame_fit.h"
#include "prep/median.h"

namespace facecap::prep::detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// MAD → σ for Gaussian noise.
constexpr double kMadToSigma = 1.4826;
// Fewest samples of a facial marker's distance to a reference before its stillness is believed.
constexpr std::int64_t kMinAnchorSamples = 30;
// Frames per regressor an anchor's model position needs (prep::detail::ModelPosition).
constexpr Eigen::Index kRowsPerRegressor = 5;

using Track = Eigen::Matrix<double, Eigen::Dynamic, 3>;  // frames × xyz, NaN rows where unavailable

double Median(std::vector<double> values) { return UpperMedian(std::move(values), kNaN); }

// Per frame: distance between the two tracks minus their model distance (NaN where either is missing).
Eigen::ArrayXd PairDeviation(const Track& a, const Track& b, double model_distance) {
  return (a - b).rowwise().norm().array() - model_distance;
}

// Moving average over ±half frames of the finite samples; NaN where the centre sample is NaN.
Eigen::ArrayXd Smooth(const Eigen::ArrayXd& x, int half) {
  const Eigen::Index frames = x.size();
  Eigen::ArrayXd sum = Eigen::ArrayXd::Zero(frames + 1), count = Eigen::ArrayXd::Zero(frames + 1);
  for (Eigen::Index f = 0; f < frames; ++f) {
    const bool finite = std::isfinite(x[f]);
    sum[f + 1] = sum[f] + (finite ? x[f] : 0.0);
    count[f + 1] = count[f] + (finite ? 1.0 : 0.0);
  }
  Eigen::ArrayXd out(frames);
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (!std::isfinite(x[f])) {
      out[f] = kNaN;
      continue;
    }
    const Eigen::Index lo = std::max<Eigen::Index>(0, f - half), hi = std::min<Eigen::Index>(frames, f + half + 1);
    out[f] = (sum[hi] - sum[lo]) / (count[hi] - count[lo]);
  }
  return out;
}

// σ of one pair-distance sample from frame-to-frame differences: a slide over tens of frames
// hardly changes consecutive samples, so this is the tracker noise even in a take full of brows.
double FrameDifferenceSigma(const std::vector<Eigen::ArrayXd>& deviations) {
  std::vector<double> steps;
  for (const auto& x : deviations)
    for (Eigen::Index f = 1; f < x.size(); ++f)
      if (std::isfinite(x[f]) && std::isfinite(x[f - 1])) steps.push_back(x[f] - x[f - 1]);
  if (steps.size() < 20) return kNaN;
  const double centre = Median(steps);
  for (double& s : steps) s = std::abs(s - centre);
  return kMadToSigma * Median(steps) / std::sqrt(2.0);
}

Eigen::Matrix3d PoseRotation(const Eigen::MatrixXd& pose, Eigen::Index f) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = pose(f, 3 * i + j);
  return r;
}

// Up to this many references every subset is tried; beyond, the greedy rule (DropDisagreeing).
constexpr int kMaxEnumeratedReferences = 10;

// The points a sliding frame is refitted on: the largest set of references whose smoothed pairs
// all agree, ties (two ears against two foreheads) broken by how many anchors agree with every one
// of them, plus those anchors. Anchors arbitrate; they never outvote a larger agreeing set of
// references. `references` and `anchors` are the point indices present in this frame; `pair(p, q)`
// is the pair's smoothed deviation (NaN counts as agreeing: nothing is known against it).
template <typename PairDeviationAt>
std::vector<int> AgreeingPoints(const std::vector<int>& references, const std::vector<int>& anchors, double threshold_mm,
                                const PairDeviationAt& pair) {
  const auto agree = [&](int p, int q) { return !(std::abs(pair(p, q)) > threshold_mm); };
  const int count = static_cast<int>(references.size());
  std::vector<int> best;
  std::size_t best_support = 0;
  std::vector<int> subset, support;
  for (unsigned mask = 1; mask < (1u << count); ++mask) {
    subset.clear();
    for (int k = 0; k < count; ++k)
      if (mask & (1u << k)) subset.push_back(references[static_cast<std::size_t>(k)]);
    if (subset.size() < 2 || subset.size() < best.size()) continue;
    bool consistent = true;
    for (std::size_t a = 0; a < subset.size() && consistent; ++a)
      for (std::size_t b = a + 1; b < subset.size() && consistent; ++b) consistent = agree(subset[a], subset[b]);
    if (!consistent) continue;
    support.clear();
    for (int anchor : anchors)
      if (std::all_of(subset.begin(), subset.end(), [&](int r) { return agree(anchor, r); })) support.push_back(anchor);
    if (subset.size() > best.size() || support.size() > best_support) {
      best = subset;
      best_support = support.size();
    }
  }
  std::vector<int> kept = best;
  for (int anchor : anchors)
    if (std::all_of(best.begin(), best.end(), [&](int r) { return agree(anchor, r); })) kept.push_back(anchor);
  return kept;
}

// An anchor's position in the head frame at the references' neutral configuration. The
// per-frame fit's error is, to first order, linear in how far the references have slid, and so
// is its view of a still anchor; regressing that view on the smoothed reference pair deviations
// and reading the intercept extrapolates to "nothing slid" — also in a take whose brows never
// rest, where the frames with the smallest deviation still carry a slid forehead's pitch.
bool ModelPosition(const Track& track, const Eigen::MatrixXd& pose, const std::vector<Eigen::ArrayXd>& all_deviations,
                   Eigen::MatrixXd& coefficients) {
  // Regressors: the pairs measured in at least half the frames (a reference lost for most of the
  // take, e.g. knocked loose and rejected, would otherwise leave no complete row).
  std::vector<Eigen::ArrayXd> deviations;
  for (const auto& d : all_deviations)
    if (2 * d.isFinite().count() >= d.size()) deviations.push_back(d);
  const Eigen::Index columns = 1 + static_cast<Eigen::Index>(deviations.size());
  std::vector<Eigen::Index> rows;
  for (Eigen::Index f = 0; f < track.rows(); ++f) {
    if (!track.row(f).allFinite() || std::isnan(pose(f, 0))) continue;
    if (std::all_of(deviations.begin(), deviations.end(), [&](const Eigen::ArrayXd& d) { return std::isfinite(d[f]); }))
      rows.push_back(f);
  }
  if (static_cast<Eigen::Index>(rows.size()) < kRowsPerRegressor * columns) return false;
  Eigen::MatrixXd design(static_cast<Eigen::Index>(rows.size()), columns), in_head(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const Eigen::Index f = rows[r], row = static_cast<Eigen::Index>(r);
    design(row, 0) = 1.0;
    for (std::size_t d = 0; d < deviations.size(); ++d) design(row, 1 + static_cast<Eigen::Index>(d)) = deviations[d][f];
    in_head.row(row) = (PoseRotation(pose, f).transpose() * (track.row(f) - pose.block<1, 3>(f, 9)).transpose()).transpose();
  }
  coefficients = design.colPivHouseholderQr().solve(in_head);
  return coefficients.allFinite();
}

}  // namespace

SlideReport HandleSlidingReferences(const SlideInput& input, const SlideOptions& options) {
  const core::Take& lab = *input.lab;
  Eigen::MatrixXd& pose = *input.pose;
  const int n = static_cast<int>(input.reference_columns.size());
  const Eigen::Index frames = lab.frame_count();
  SlideReport report;
  report.dropped_samples.assign(static_cast<std::size_t>(n), 0);

  // Points: the references first, anchors appended once chosen. Tracks hold lab positions.
  std::vector<Track> tracks;
  std::vector<Eigen::Vector3d> model = input.reference_neutral;
  for (int i = 0; i < n; ++i) {
    Track track = Track::Constant(frames, 3, kNaN);
    const int column = input.reference_columns[static_cast<std::size_t>(i)];
    for (Eigen::Index f = 0; f < frames; ++f)
      if (input.accepted(f, i)) track.row(f) = lab.Position(f, column).cast<double>().transpose();
    tracks.push_back(std::move(track));
  }
  std::vector<Eigen::ArrayXd> reference_pairs;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) reference_pairs.push_back(PairDeviation(tracks[i], tracks[j], (model[i] - model[j]).norm()));
  report.pair_noise_mm = FrameDifferenceSigma(reference_pairs);
  if (!(report.pair_noise_mm > 0)) return report;  // too few samples to know the noise: leave the per-frame fit
  const int half = lab.rate_hz > 0 ? static_cast<int>(std::lround(options.window_s * lab.rate_hz)) : 0;
  report.threshold_mm = options.threshold * report.pair_noise_mm / std::sqrt(2.0 * half + 1.0);

  std::vector<Eigen::ArrayXd> smoothed_reference_pairs;
  for (const auto& series : reference_pairs) smoothed_reference_pairs.push_back(Smooth(series, half));
  std::vector<bool> sliding(static_cast<std::size_t>(frames), false);  // valid frames with a disagreeing pair
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (std::isnan(pose(f, 0))) continue;
    bool agree = true;
    for (const auto& series : smoothed_reference_pairs) agree = agree && !(std::abs(series[f]) > report.threshold_mm);
    sliding[static_cast<std::size_t>(f)] = !agree;
    report.sliding_frames += agree ? 0 : 1;
  }
  report.quiet.assign(static_cast<std::size_t>(frames), false);
  for (Eigen::Index f = 0; f < frames; ++f)
    report.quiet[static_cast<std::size_t>(f)] = !std::isnan(pose(f, 0)) && !sliding[static_cast<std::size_t>(f)];
  if (report.sliding_frames == 0) return report;

  // Anchors: facial markers whose distances to at least two references hold (RMS about their
  // median over the take within anchor_max_spread_mm): distances do not depend on the pose, so
  // brows (which move with the forehead skin) and lips fail however the pose is estimated.
  for (int m : input.layout->IndicesWithRole(core::MarkerRole::kFacial)) {
    const int column = lab.FindMarker(input.layout->markers[static_cast<std::size_t>(m)].name);
    if (column < 0) continue;
    Track track = Track::Constant(frames, 3, kNaN);
    for (Eigen::Index f = 0; f < frames; ++f) {
      if (!lab.IsPresent(f, column) || (lab.flags(f, column) & core::kInvalid) || std::isnan(pose(f, 0))) continue;
      track.row(f) = lab.Position(f, column).cast<double>().transpose();
    }
    std::vector<double> spreads;
    for (int i = 0; i < n; ++i) {
      const Eigen::ArrayXd distance = (track - tracks[i]).rowwise().norm().array();
      std::vector<double> finite;
      for (Eigen::Index f = 0; f < frames; ++f)
        if (std::isfinite(distance[f])) finite.push_back(distance[f]);
      if (static_cast<std::int64_t>(finite.size()) < kMinAnchorSamples) continue;
      const double centre = Median(finite);
      double sum = 0.0;
      for (double d : finite) sum += (d - centre) * (d - centre);
      spreads.push_back(std::sqrt(sum / static_cast<double>(finite.size())));
    }
    if (spreads.size() < 2) continue;
    std::sort(spreads.begin(), spreads.end());
    if (spreads[1] > options.anchor_max_spread_mm) continue;
    // A model given from outside (HeadFrameSessionModel) places the anchor; otherwise the take's
    // own regression does.
    const std::string& name = input.layout->markers[static_cast<std::size_t>(m)].name;
    const HeadFrameSessionModel::Marker* given = input.session_model ? input.session_model->Find(name) : nullptr;
    Eigen::Vector3d centre;
    if (given) {
      centre = given->position_mm;
      ++report.session_anchors;
    } else {
      Eigen::MatrixXd coefficients;  // row 0: the model position
      if (!ModelPosition(track, pose, smoothed_reference_pairs, coefficients)) continue;
      centre = coefficients.row(0).transpose();
    }
    report.anchors.push_back(name);
    report.anchor_spread_mm.push_back(spreads[1]);
    tracks.push_back(std::move(track));
    model.push_back(centre);
  }

  // Smoothed deviations of every pair of points (references reuse theirs).
  const int points = static_cast<int>(tracks.size());
  std::vector<Eigen::ArrayXd> smoothed(static_cast<std::size_t>(points * points));
  auto at = [&](int p, int q) -> Eigen::ArrayXd& { return smoothed[static_cast<std::size_t>(std::min(p, q) * points + std::max(p, q))]; };
  for (int p = 0, k = 0; p < n; ++p)
    for (int q = p + 1; q < n; ++q) at(p, q) = std::move(smoothed_reference_pairs[static_cast<std::size_t>(k++)]);
  for (int p = 0; p < points; ++p)
    for (int q = std::max(p + 1, n); q < points; ++q)
      at(p, q) = Smooth(PairDeviation(tracks[p], tracks[q], (model[p] - model[q]).norm()), half);

  std::vector<Eigen::Vector3d> measured(static_cast<std::size_t>(points));
  std::vector<int> kept, present_references, present_anchors;
  const Eigen::MatrixXd first_pose = pose;
  std::vector<bool> refitted(static_cast<std::size_t>(frames), false);
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (!sliding[static_cast<std::size_t>(f)]) continue;
    present_references.clear();
    present_anchors.clear();
    for (int p = 0; p < points; ++p) {
      if (!tracks[p].row(f).allFinite()) continue;
      measured[static_cast<std::size_t>(p)] = tracks[p].row(f).transpose();
      (p < n ? present_references : present_anchors).push_back(p);
    }
    const auto pair_at = [&](int p, int q) { return at(p, q)[f]; };
    if (n <= kMaxEnumeratedReferences) {
      kept = AgreeingPoints(present_references, present_anchors, report.threshold_mm, pair_at);
    } else {
      kept = present_references;
      kept.insert(kept.end(), present_anchors.begin(), present_anchors.end());
      DropDisagreeing(kept, 3, report.threshold_mm, pair_at);  // a pose needs three points
    }
    // Anchors only arbitrate: a pose needs two references that agree besides them, and enough points.
    const auto kept_references = std::count_if(kept.begin(), kept.end(), [&](int p) { return p < n; });
    if (kept_references < 2 || static_cast<int>(kept.size()) < std::max(3, std::min(options.min_references, points)) ||
        !NonCollinear(model, kept))
      continue;
    const RigidFit fit = FitRigid(model, measured, kept);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) pose(f, 3 * r + c) = fit.rotation(r, c);
    pose.block<1, 3>(f, 9) = fit.translation.transpose();
    (*input.residual_mm)[static_cast<std::size_t>(f)] = fit.rms_mm;
    for (int i = 0; i < n; ++i)
      if (input.accepted(f, i) && std::find(kept.begin(), kept.end(), i) == kept.end())
        ++report.dropped_samples[static_cast<std::size_t>(i)];
    ++report.refitted_frames;
    refitted[static_cast<std::size_t>(f)] = true;
  }
  if (report.refitted_frames == 0) return report;

  // The refit pins the pose on fewer or weaker points (ears and a nose tip fix the pitch less well
  // than four references did), but what it corrects — the pull of a slide — is as smooth as the
  // slide. So keep the per-frame fit and add the refit's correction smoothed over the window:
  // the per-frame noise stays that of all references, the slide's pull goes.
  Eigen::MatrixXd correction = Eigen::MatrixXd::Constant(frames, 6, kNaN);  // rotation vector, translation (head1 frame)
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (!refitted[static_cast<std::size_t>(f)]) continue;
    const Eigen::Matrix3d r1 = PoseRotation(first_pose, f);
    const Eigen::AngleAxisd delta(r1.transpose() * PoseRotation(pose, f));
    correction.block<1, 3>(f, 0) = (delta.angle() * delta.axis()).transpose();
    correction.block<1, 3>(f, 3) = (r1.transpose() * (pose.block<1, 3>(f, 9) - first_pose.block<1, 3>(f, 9)).transpose()).transpose();
  }
  const int smooth_half = lab.rate_hz > 0 ? static_cast<int>(std::lround(options.smoothing_s * lab.rate_hz)) : 0;
  for (int k = 0; k < 6; ++k) correction.col(k) = Smooth(correction.col(k).array(), smooth_half).matrix();
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (!refitted[static_cast<std::size_t>(f)]) continue;
    const Eigen::Matrix3d r1 = PoseRotation(first_pose, f);
    const Eigen::Vector3d omega = correction.block<1, 3>(f, 0).transpose();
    const double angle = omega.norm();
    const Eigen::Matrix3d delta = angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d r = r1 * delta;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) pose(f, 3 * i + j) = r(i, j);
    pose.block<1, 3>(f, 9) = first_pose.block<1, 3>(f, 9) + (r1 * correction.block<1, 3>(f, 3).transpose()).transpose();
    report.changed.push_back(f);
  }
  return report;
}

}  // namespace facecap::prep::detail

namespace facecap::prep {
namespace {

// Fewest quiet frames of a marker in one take before that take's median counts.
constexpr std::int64_t kMinQuietFramesPerTake = 20;

// Median of values weighted by weights (the smallest value whose cumulative weight reaches half).
double WeightedMedian(std::vector<std::pair<double, double>> value_weight) {
  std::sort(value_weight.begin(), value_weight.end());
  double total = 0.0;
  for (const auto& [value, weight] : value_weight) total += weight;
  double cumulative = 0.0;
  for (const auto& [value, weight] : value_weight)
    if ((cumulative += weight) >= 0.5 * total) return value;
  return value_weight.empty() ? detail::kNaN : value_weight.back().first;
}

}  // namespace

const HeadFrameSessionModel::Marker* HeadFrameSessionModel::Find(const std::string& name) const {
  for (const auto& marker : markers)
    if (marker.name == name) return &marker;
  return nullptr;
}

void HeadFrameModelBuilder::Add(const std::string& take_id, const core::Take& head, const std::vector<bool>& quiet,
                                const core::MarkerLayout& layout) {
  std::vector<std::pair<std::string, TakeMedian>> medians;
  std::int64_t quiet_count = 0;
  for (bool q : quiet) quiet_count += q ? 1 : 0;
  std::vector<double> axis[3];
  for (int m : layout.IndicesWithRole(core::MarkerRole::kFacial)) {
    const std::string& name = layout.markers[static_cast<std::size_t>(m)].name;
    const int column = head.FindMarker(name);
    if (column < 0) continue;
    for (auto& values : axis) values.clear();
    for (std::int64_t f = 0; f < head.frame_count() && f < static_cast<std::int64_t>(quiet.size()); ++f) {
      if (!quiet[static_cast<std::size_t>(f)] || !head.IsPresent(f, column) || (head.flags(f, column) & core::kInvalid))
        continue;
      const Eigen::Vector3d p = head.Position(f, column).cast<double>();
      if (!p.allFinite()) continue;
      for (int k = 0; k < 3; ++k) axis[k].push_back(p[k]);
    }
    const auto count = static_cast<std::int64_t>(axis[0].size());
    if (count < kMinQuietFramesPerTake) continue;
    TakeMedian median{{detail::Median(axis[0]), detail::Median(axis[1]), detail::Median(axis[2])}, count};
    medians.emplace_back(name, median);
  }
  std::lock_guard lock(mutex_);
  take_frames_[take_id] = head.frame_count();
  quiet_frames_ += quiet_count;
  for (auto& [name, median] : medians) per_marker_[name].push_back(median);
}

void HeadFrameModelBuilder::AddSlideGains(const std::vector<std::string>& references,
                                          const std::vector<detail::SlideGain>& gains,
                                          const std::vector<Eigen::MatrixXd>& information) {
  std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < references.size() && i < gains.size() && i < information.size(); ++i) {
    Eigen::VectorXd g(3 * detail::kSlideFeatures);  // row-major, as the information matrix orders it
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < detail::kSlideFeatures; ++j) g[k * detail::kSlideFeatures + j] = gains[i](k, j);
    auto& [sum_information, sum_weighted] = gain_normal_[references[i]];
    if (sum_information.size() == 0) {
      sum_information = Eigen::MatrixXd::Zero(information[i].rows(), information[i].cols());
      sum_weighted = Eigen::VectorXd::Zero(information[i].rows());
    }
    sum_information += information[i];
    sum_weighted += information[i] * g;
  }
}

HeadFrameSessionModel HeadFrameModelBuilder::Build() const {
  std::lock_guard lock(mutex_);
  HeadFrameSessionModel model;
  for (const auto& [name, normal] : gain_normal_) {
    // A small ridge keeps a feature no take exercised (no brow ever lowered) at zero gain.
    Eigen::MatrixXd information = normal.first;
    information.diagonal().array() += 1e-6 * std::max(1.0, information.diagonal().maxCoeff());
    const Eigen::VectorXd g = information.ldlt().solve(normal.second);
    detail::SlideGain gain;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < detail::kSlideFeatures; ++j) gain(k, j) = g[k * detail::kSlideFeatures + j];
    if (gain.allFinite()) model.slide_gains[name] = gain;
  }
  model.take_frames = take_frames_;
  model.quiet_frames = quiet_frames_;
  for (const auto& [name, takes] : per_marker_) {
    HeadFrameSessionModel::Marker marker{name, Eigen::Vector3d::Zero(), 0, static_cast<int>(takes.size())};
    for (int k = 0; k < 3; ++k) {
      std::vector<std::pair<double, double>> values;
      for (const auto& take : takes) values.emplace_back(take.position[k], static_cast<double>(take.frames));
      marker.position_mm[k] = WeightedMedian(std::move(values));
    }
    for (const auto& take : takes) marker.quiet_frames += take.frames;
    model.markers.push_back(std::move(marker));
  }
  return model;
}

}  // namespace facecap::prep

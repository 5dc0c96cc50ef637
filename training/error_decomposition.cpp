#include "training/error_decomposition.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "core/error.h"
#include "training/trainer.h"

namespace facecap::train {
namespace {

void CheckShapes(const std::vector<Eigen::MatrixXd>& predicted, const std::vector<Eigen::MatrixXd>& reference) {
  if (predicted.size() != reference.size())
    throw Error("error decomposition: " + std::to_string(predicted.size()) + " predicted utterances, " +
                std::to_string(reference.size()) + " reference ones (expected the same number)");
  for (std::size_t i = 0; i < predicted.size(); ++i)
    if (predicted[i].rows() != reference[i].rows() || predicted[i].cols() != reference[i].cols())
      throw Error("error decomposition: utterance " + std::to_string(i) + " is " + std::to_string(predicted[i].rows()) +
                  "×" + std::to_string(predicted[i].cols()) + " predicted, " + std::to_string(reference[i].rows()) + "×" +
                  std::to_string(reference[i].cols()) + " reference (expected the same shape)");
}

// Residual of one utterance with its per-column mean removed; the removed means in `offset`.
Eigen::MatrixXd CentredResidual(const Eigen::MatrixXd& predicted, const Eigen::MatrixXd& reference, Eigen::RowVectorXd& offset) {
  Eigen::MatrixXd residual = predicted - reference;
  offset = residual.rows() > 0 ? Eigen::RowVectorXd(residual.colwise().mean()) : Eigen::RowVectorXd::Zero(residual.cols());
  residual.rowwise() -= offset;
  return residual;
}

double Values(const std::vector<Eigen::MatrixXd>& matrices) {
  double n = 0;
  for (const auto& m : matrices) n += static_cast<double>(m.size());
  return n;
}

}  // namespace

double PooledRmse(const std::vector<Eigen::MatrixXd>& predicted, const std::vector<Eigen::MatrixXd>& reference) {
  CheckShapes(predicted, reference);
  double sum = 0;
  for (std::size_t i = 0; i < predicted.size(); ++i) sum += (predicted[i] - reference[i]).squaredNorm();
  const double n = Values(predicted);
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

double UtteranceCentredRmse(const std::vector<Eigen::MatrixXd>& predicted, const std::vector<Eigen::MatrixXd>& reference) {
  CheckShapes(predicted, reference);
  double sum = 0;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    Eigen::RowVectorXd offset;
    sum += CentredResidual(predicted[i], reference[i], offset).squaredNorm();
  }
  const double n = Values(predicted);
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

Eigen::MatrixXd GaussianLowPass(const Eigen::MatrixXd& x, const std::vector<double>& times_s, double cutoff_hz) {
  if (!(cutoff_hz > 0) || !std::isfinite(cutoff_hz))
    throw Error("low-pass: cutoff " + std::to_string(cutoff_hz) + " Hz (expected a finite frequency > 0)");
  if (static_cast<Eigen::Index>(times_s.size()) != x.rows())
    throw Error("low-pass: " + std::to_string(times_s.size()) + " times for " + std::to_string(x.rows()) +
                " rows (expected one time per row)");
  const double sigma = std::sqrt(2 * std::numbers::ln2) / (2 * std::numbers::pi * cutoff_hz);
  const double reach = 3.5 * sigma;  // weights beyond are below 0.3 % of the centre's
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(x.rows(), x.cols());
  std::size_t first = 0;  // first row within reach of row k
  for (std::size_t k = 0; k < times_s.size(); ++k) {
    while (times_s[first] < times_s[k] - reach) ++first;
    double weights = 0;
    for (std::size_t j = first; j < times_s.size() && times_s[j] <= times_s[k] + reach; ++j) {
      const double d = (times_s[j] - times_s[k]) / sigma;
      const double w = std::exp(-0.5 * d * d);
      out.row(static_cast<Eigen::Index>(k)) += w * x.row(static_cast<Eigen::Index>(j));
      weights += w;
    }
    out.row(static_cast<Eigen::Index>(k)) /= weights;
  }
  return out;
}

ErrorBands SplitErrorBands(const std::vector<Eigen::MatrixXd>& predicted, const std::vector<Eigen::MatrixXd>& reference,
                           const std::vector<std::vector<double>>& times_s, double cutoff_hz) {
  CheckShapes(predicted, reference);
  if (times_s.size() != predicted.size())
    throw Error("error decomposition: times for " + std::to_string(times_s.size()) + " utterances, " +
                std::to_string(predicted.size()) + " utterances (expected one time list each)");
  double total = 0, offset = 0, centred = 0, slow = 0, speech = 0;
  for (std::size_t i = 0; i < predicted.size(); ++i) {
    Eigen::RowVectorXd mean;
    const Eigen::MatrixXd residual = CentredResidual(predicted[i], reference[i], mean);
    const Eigen::MatrixXd low = GaussianLowPass(residual, times_s[i], cutoff_hz);
    total += (predicted[i] - reference[i]).squaredNorm();
    offset += mean.squaredNorm() * static_cast<double>(residual.rows());
    centred += residual.squaredNorm();
    slow += low.squaredNorm();
    speech += (residual - low).squaredNorm();
  }
  const double n = Values(predicted);
  if (n == 0) return {};
  return {std::sqrt(total / n), std::sqrt(offset / n), std::sqrt(centred / n), std::sqrt(slow / n), std::sqrt(speech / n)};
}

void ShiftVisemeBoundaries(prep::Corpus& corpus, double shift_s) {
  if (!std::isfinite(shift_s)) throw Error("label shift: " + std::to_string(shift_s) + " s (expected a finite time)");
  for (auto& u : corpus.utterances) {
    auto& v = u.visemes;
    if (v.size() < 2) continue;
    const double first = v.front().start_s, last = v.back().end_s;
    // One monotone map for every inner boundary, so the order of the boundaries is kept.
    const auto move = [&](double t) { return std::clamp(t + shift_s, first, last); };
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i > 0) v[i].start_s = move(v[i].start_s);
      if (i + 1 < v.size()) v[i].end_s = move(v[i].end_s);
    }
  }
}

void RemoveTrainingUtteranceOffsets(prep::Corpus& corpus) {
  std::map<std::string, std::pair<Eigen::RowVectorXd, double>> level;  // per emotion: Σ of usable frames, their count
  std::vector<Eigen::RowVectorXd> means(corpus.utterances.size());
  for (std::size_t i = 0; i < corpus.utterances.size(); ++i) {
    const auto& u = corpus.utterances[i];
    if (u.split != "train") continue;
    std::int64_t filled = 0, invalid = 0;
    const auto rows = UsableRows(u, corpus.marker_names.size(), filled, invalid);
    if (rows.empty()) continue;
    means[i] = SelectRows(u.faps, rows).colwise().mean();
    auto& [sum, count] = level.try_emplace(u.emotion, Eigen::RowVectorXd::Zero(u.faps.cols()), 0.0).first->second;
    sum += means[i] * static_cast<double>(rows.size());
    count += static_cast<double>(rows.size());
  }
  for (std::size_t i = 0; i < corpus.utterances.size(); ++i) {
    if (means[i].size() == 0) continue;
    auto& u = corpus.utterances[i];
    const auto& [sum, count] = level.at(u.emotion);
    u.faps.rowwise() += sum / count - means[i];  // missing values stay NaN
  }
}

}  // namespace facecap::train

#include "training/emotion_features.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/error.h"

namespace facecap::train {
namespace {

constexpr FeatureBlock kAllBlocks[] = {FeatureBlock::kMean,      FeatureBlock::kSpread, FeatureBlock::kSpeed,
                                       FeatureBlock::kPeakSpeed, FeatureBlock::kRange,  FeatureBlock::kTempo,
                                       FeatureBlock::kCoupling};

// Linear interpolation between order statistics (numpy's default), of a sorted vector.
double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double at = q * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(at));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (at - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

// Every statistic of one FAP column that any per-FAP block needs.
struct ColumnStats {
  double mean = 0, sd = 0, speed = 0, peak_speed = 0, range = 0, crossings_per_s = 0;
};

ColumnStats DescribeColumn(const Eigen::MatrixXd& faps, Eigen::Index j, double fps) {
  std::vector<double> values, speeds;
  double sum = 0.0;
  for (Eigen::Index t = 0; t < faps.rows(); ++t) {
    const double v = faps(t, j);
    if (!std::isfinite(v)) continue;
    values.push_back(v);
    sum += v;
    if (t + 1 < faps.rows() && std::isfinite(faps(t + 1, j))) speeds.push_back(std::abs(faps(t + 1, j) - v) * fps);
  }
  if (speeds.empty()) {
    throw Error("emotion features: FAP column " + std::to_string(j) + " has " + std::to_string(values.size()) +
                " finite frames and no two consecutive ones (of " + std::to_string(faps.rows()) +
                " frames); the utterance is too short or too damaged to describe");
  }
  ColumnStats s;
  s.mean = sum / static_cast<double>(values.size());
  double variance = 0.0;  // two passes: exact for the small offsets FAPs have around large means
  for (double v : values) variance += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(variance / static_cast<double>(values.size()));
  double speed_sum = 0.0;
  for (double v : speeds) speed_sum += v;
  s.speed = speed_sum / static_cast<double>(speeds.size());
  // Mean crossings between consecutive finite frames; the time spanned is the pairs counted.
  std::int64_t crossings = 0;
  for (Eigen::Index t = 0; t + 1 < faps.rows(); ++t) {
    const double a = faps(t, j), b = faps(t + 1, j);
    if (std::isfinite(a) && std::isfinite(b) && (a - s.mean) * (b - s.mean) < 0) ++crossings;
  }
  s.crossings_per_s = static_cast<double>(crossings) * fps / static_cast<double>(speeds.size());
  std::sort(speeds.begin(), speeds.end());
  s.peak_speed = Percentile(speeds, 0.90);
  std::sort(values.begin(), values.end());
  s.range = Percentile(values, 0.95) - Percentile(values, 0.05);
  return s;
}

double Pearson(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double n = 0, ma = 0, mb = 0;
  for (Eigen::Index t = 0; t < a.size(); ++t)
    if (std::isfinite(a[t]) && std::isfinite(b[t])) ma += a[t], mb += b[t], n += 1;
  if (n < 2) return 0.0;
  ma /= n, mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (Eigen::Index t = 0; t < a.size(); ++t) {
    if (!std::isfinite(a[t]) || !std::isfinite(b[t])) continue;
    sab += (a[t] - ma) * (b[t] - mb), saa += (a[t] - ma) * (a[t] - ma), sbb += (b[t] - mb) * (b[t] - mb);
  }
  // A region that does not move says nothing about coupling: 0, not NaN.
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

// Frame-wise mean of each coupling region present in `fap_ids` (NaN where a member is missing).
std::vector<Eigen::VectorXd> RegionSignals(const Eigen::MatrixXd& faps, const std::vector<int>& fap_ids) {
  std::vector<Eigen::VectorXd> signals;
  for (const FaceRegion& region : CouplingRegions()) {
    std::vector<Eigen::Index> columns;
    for (int id : region.fap_ids) {
      const auto it = std::find(fap_ids.begin(), fap_ids.end(), id);
      if (it != fap_ids.end()) columns.push_back(it - fap_ids.begin());
    }
    if (columns.empty()) continue;
    Eigen::VectorXd signal = Eigen::VectorXd::Zero(faps.rows());
    for (Eigen::Index c : columns) signal += faps.col(c);  // NaN propagates: the frame drops out
    signals.push_back(signal / static_cast<double>(columns.size()));
  }
  return signals;
}

}  // namespace

const char* BlockName(FeatureBlock block) {
  switch (block) {
    case FeatureBlock::kMean: return "mean";
    case FeatureBlock::kSpread: return "spread";
    case FeatureBlock::kSpeed: return "speed";
    case FeatureBlock::kPeakSpeed: return "peak-speed";
    case FeatureBlock::kRange: return "range";
    case FeatureBlock::kTempo: return "tempo";
    case FeatureBlock::kCoupling: return "coupling";
  }
  return "?";
}

const std::vector<FaceRegion>& CouplingRegions() {
  static const std::vector<FaceRegion> regions = {
      {"jaw open", {3}},          {"jaw thrust", {14}},          {"upper lip", {51, 55, 56}},
      {"lower lip", {52, 57, 58}}, {"lip corners out", {53, 54}}, {"lip corners up", {59, 60}},
      {"lips forward", {16, 17}},  {"chin", {18}},                {"brows inner", {31, 32}},
      {"brows middle", {33, 34}},  {"brows outer", {35, 36}},     {"brows squeeze", {37, 38}},
      {"cheeks puff", {39, 40}},   {"cheeks lift", {41, 42}},
  };
  return regions;
}

FeatureSet FeatureSet::Default() {
  // Scale-free blocks only: no level statistic, so neither a posture nor an intensity can be
  // recognised on its own (docs/model.md, "Recognisability", has the measurements).
  return {{FeatureBlock::kTempo, FeatureBlock::kCoupling}};
}

FeatureSet FeatureSet::Legacy() { return {{FeatureBlock::kMean, FeatureBlock::kSpread, FeatureBlock::kSpeed}}; }

FeatureSet FeatureSet::Parse(const std::string& text) {
  FeatureSet set;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find('+', start), text.size());
    const std::string name = text.substr(start, end - start);
    const auto* found = std::find_if(std::begin(kAllBlocks), std::end(kAllBlocks),
                                     [&](FeatureBlock b) { return name == BlockName(b); });
    if (found == std::end(kAllBlocks)) {
      std::string known;
      for (FeatureBlock b : kAllBlocks) known += (known.empty() ? "" : ", ") + std::string(BlockName(b));
      throw Error("emotion features: \"" + name + "\" in \"" + text + "\" is not a feature block; expected blocks joined by '+' from: " + known);
    }
    if (set.Has(*found)) throw Error("emotion features: block \"" + name + "\" is given twice in \"" + text + "\"");
    set.blocks.push_back(*found);
    start = end + 1;
  }
  return set;
}

std::string FeatureSet::Name() const {
  std::string name;
  for (FeatureBlock b : blocks) name += (name.empty() ? "" : "+") + std::string(BlockName(b));
  return name;
}

std::string FeatureSet::Description() const {
  std::string text;
  for (FeatureBlock b : blocks) {
    const char* phrase = "";
    switch (b) {
      case FeatureBlock::kMean: phrase = "mean"; break;
      case FeatureBlock::kSpread: phrase = "standard deviation"; break;
      case FeatureBlock::kSpeed: phrase = "mean |velocity|"; break;
      case FeatureBlock::kPeakSpeed: phrase = "90th-percentile |velocity|"; break;
      case FeatureBlock::kRange: phrase = "5–95 % range"; break;
      case FeatureBlock::kTempo: phrase = "tempo (|velocity|/SD, mean crossings per s)"; break;
      case FeatureBlock::kCoupling: phrase = "region coupling (correlations between 14 face regions)"; break;
    }
    text += (text.empty() ? "" : ", ") + std::string(phrase);
  }
  return "per utterance: " + text;
}

bool FeatureSet::Has(FeatureBlock block) const { return std::find(blocks.begin(), blocks.end(), block) != blocks.end(); }

Eigen::VectorXd EmotionFeatures(const Eigen::MatrixXd& faps, double fps, const std::vector<int>& fap_ids,
                                const FeatureSet& set) {
  if (!(fps > 0) || !std::isfinite(fps)) {
    throw Error("emotion features: fps = " + std::to_string(fps) + " must be a positive frame rate");
  }
  const Eigen::Index d = faps.cols();
  if (d == 0) throw Error("emotion features: the FAP matrix has no columns");
  if (set.blocks.empty()) throw Error("emotion features: the feature set has no blocks");
  std::vector<ColumnStats> columns;
  for (Eigen::Index j = 0; j < d; ++j) columns.push_back(DescribeColumn(faps, j, fps));

  std::vector<double> out;
  for (FeatureBlock block : set.blocks) {
    if (block == FeatureBlock::kCoupling) {
      if (static_cast<Eigen::Index>(fap_ids.size()) != d) {
        throw Error("emotion features: the coupling block needs the FAP id of each of the " + std::to_string(d) +
                    " columns, got " + std::to_string(fap_ids.size()) + " ids");
      }
      const auto signals = RegionSignals(faps, fap_ids);
      if (signals.size() < 2) {
        throw Error("emotion features: the coupling block needs at least 2 face regions among the FAP columns, found " +
                    std::to_string(signals.size()));
      }
      for (std::size_t a = 0; a < signals.size(); ++a)
        for (std::size_t b = a + 1; b < signals.size(); ++b) out.push_back(Pearson(signals[a], signals[b]));
      continue;
    }
    for (const ColumnStats& s : columns) {
      switch (block) {
        case FeatureBlock::kMean: out.push_back(s.mean); break;
        case FeatureBlock::kSpread: out.push_back(s.sd); break;
        case FeatureBlock::kSpeed: out.push_back(s.speed); break;
        case FeatureBlock::kPeakSpeed: out.push_back(s.peak_speed); break;
        case FeatureBlock::kRange: out.push_back(s.range); break;
        case FeatureBlock::kTempo: out.push_back(s.sd > 1e-12 ? s.speed / s.sd : 0.0); break;
        case FeatureBlock::kCoupling: break;
      }
    }
    if (block == FeatureBlock::kTempo)
      for (const ColumnStats& s : columns) out.push_back(s.crossings_per_s);
  }
  return Eigen::Map<const Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size()));
}

Eigen::VectorXd EmotionFeatures(const Eigen::MatrixXd& faps, double fps) {
  return EmotionFeatures(faps, fps, {}, FeatureSet::Legacy());
}

}  // namespace facecap::train

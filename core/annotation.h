#pragma once
// Time-aligned labels: a set of named tiers as in a Praat TextGrid (interval and point tiers).
// Times are seconds in the time base of the file they came from (audio time for aligner output,
// take time once prep has mapped them).
#include <string>
#include <vector>

namespace facecap::core {

enum class TierKind { kInterval, kPoint };

struct Interval {
  double start_s = 0.0;
  double end_s = 0.0;
  std::string label;  // UTF-8; empty = unlabelled stretch (Praat's "")
};

struct PointLabel {
  double time_s = 0.0;
  std::string label;
};

struct LabelTier {
  std::string name;
  TierKind kind = TierKind::kInterval;
  double start_s = 0.0;
  double end_s = 0.0;
  std::vector<Interval> intervals;  // kInterval: ordered, non-overlapping
  std::vector<PointLabel> points;   // kPoint: ordered by time

  std::size_t size() const { return kind == TierKind::kInterval ? intervals.size() : points.size(); }
};

struct Annotation {
  double start_s = 0.0;
  double end_s = 0.0;
  std::vector<LabelTier> tiers;

  // First tier with this exact name, or nullptr.
  const LabelTier* FindTier(const std::string& name) const;
  LabelTier* FindTier(const std::string& name);
};

const char* ToString(TierKind kind);

}  // namespace facecap::core

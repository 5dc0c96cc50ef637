#include "prep/sync_detect.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "core/error.h"
#include "core/parallel.h"
#include "prep/sync_window.h"

namespace facecap::prep {
namespace {

using detail::Crossing;
using detail::kWindowSamples;
using detail::Median;
using detail::Window;

// Level windows around an edge, in samples from the steepest difference. At 48 kHz the 8 kHz
// one-pole settles to 98 % within 3 samples, so levels 3..7 samples away are the flat parts.
constexpr std::int64_t kLevelNear = 3, kLevelFar = 7;
constexpr std::int64_t kMaxRun = 8;  // a band-limited step spans a few samples, not more

// Robust noise of the first difference from ≤ 200 000 evenly spread samples: the MAD ignores the
// sparse edges (≤ 2 per frame period) and speech bursts that are not the majority of the file.
// Read window by window, on every core.
double DifferenceNoise(const ChannelSource& source) {
  const std::int64_t count = source.count();
  if (count < 2) return 0;
  const std::int64_t step = std::max<std::int64_t>(1, count / 200000);
  // Sample 1 + k·step and the one before it, k < n.
  const std::int64_t n = (count - 2) / step + 1;
  std::vector<double> values(static_cast<std::size_t>(n));
  const std::int64_t per_window = std::max<std::int64_t>(1, kWindowSamples / step);
  const std::int64_t windows = (n + per_window - 1) / per_window;
  core::ParallelFor(static_cast<std::size_t>(windows), core::HardwareThreads(), [&](std::size_t w) {
    thread_local std::vector<float> storage;
    Window x(count, storage);
    const std::int64_t first = static_cast<std::int64_t>(w) * per_window, last = std::min(n, first + per_window);
    x.Hold(source, first * step, 1 + (last - 1) * step + 1);
    for (std::int64_t k = first; k < last; ++k) {
      const std::int64_t i = 1 + k * step;
      values[static_cast<std::size_t>(k)] = std::abs(static_cast<double>(x[i]) - x[i - 1]);
    }
  });
  return 1.4826 * Median(values);
}

template <typename View>
double MeanOf(const View& x, std::int64_t from, std::int64_t to) {  // [from, to]
  double sum = 0;
  for (std::int64_t i = from; i <= to; ++i) sum += x[i];
  return sum / static_cast<double>(to - from + 1);
}

// Whether any first difference in [from, to) may exceed `threshold` (x[from - 1] exists). Cheap
// and conservative: in float, against a slightly lower bound (the exact test in double follows),
// and NaN counts as a step, as it does there. A loop without branches, so it vectorises.
template <typename View>
bool MayStep(const View& x, std::int64_t from, std::int64_t to, double threshold) {
  const float bound = static_cast<float>(threshold) * 0.999f;
  bool any = false;
  for (std::int64_t i = from; i < to; ++i) any |= !(std::abs(x[i] - x[i - 1]) <= bound);
  return any;
}

struct EdgeRange {
  std::vector<SyncEdge> edges;
  std::int64_t resume = 0;  // the first sample the scan did not look at (a step may reach past `to`)
};

// The edges whose steps start in [from, to), scanning as one pass from `from` would.
template <typename View>
EdgeRange ScanEdges(const View& x, std::int64_t from, std::int64_t to, double threshold) {
  constexpr std::int64_t kBlock = 64;  // most blocks of a sync channel hold no step: skipped whole
  EdgeRange range;
  const std::int64_t end = std::min(to, x.count - kLevelFar - kMaxRun);
  std::int64_t i = std::max(from, kLevelFar + 1);
  while (i < end) {
    const std::int64_t block_end = std::min(i + kBlock, end);
    if (!MayStep(x, i, block_end, threshold)) {
      i = block_end;
      continue;
    }
    for (; i < block_end; ++i) {
      const double d = static_cast<double>(x[i]) - x[i - 1];
      if (std::abs(d) <= threshold) continue;
      // The steepest difference of this step: the run of same-signed large differences.
      const bool rising = d > 0;
      std::int64_t peak = i;
      double steepest = std::abs(d);
      for (std::int64_t j = i + 1; j < i + kMaxRun; ++j) {
        const double dj = static_cast<double>(x[j]) - x[j - 1];
        if ((dj > 0) != rising || std::abs(dj) < 0.5 * threshold) break;
        if (std::abs(dj) > steepest) steepest = std::abs(dj), peak = j;
      }
      const double before = MeanOf(x, peak - kLevelFar, peak - kLevelNear - 1);
      const double after = MeanOf(x, peak + kLevelNear, peak + kLevelFar);
      const double height = after - before;
      i = peak + kLevelNear;  // one edge per step
      if ((height > 0) != rising || std::abs(height) < threshold) continue;
      const double position =
          Crossing(x, peak - kLevelNear - 1, peak + kLevelNear, 0.5 * (before + after), static_cast<double>(peak) - 0.5);
      if (std::isnan(position)) continue;
      range.edges.push_back({position, static_cast<float>(height)});
    }
  }
  range.resume = std::max(i, to);
  return range;
}

// ScanEdges over [from, to) of `source`, window by window.
EdgeRange ScanPart(const ChannelSource& source, std::int64_t from, std::int64_t to, double threshold) {
  // A step is looked at from a sample before it to kLevelFar + kMaxRun after.
  constexpr std::int64_t kBefore = 2 * kLevelFar, kAfter = 2 * (kLevelFar + kMaxRun);
  thread_local std::vector<float> storage;
  Window x(source.count(), storage);
  EdgeRange part;
  part.resume = from;
  for (std::int64_t w = from; w < to; w += kWindowSamples) {
    const std::int64_t end = std::min(to, w + kWindowSamples);
    if (part.resume >= end) continue;
    const std::int64_t start = std::max(part.resume, w);
    x.Hold(source, start - kBefore, end + kAfter);
    EdgeRange range = ScanEdges(x, start, end, threshold);
    part.edges.insert(part.edges.end(), range.edges.begin(), range.edges.end());
    part.resume = range.resume;
  }
  part.resume = std::max(part.resume, to);
  return part;
}

}  // namespace

EdgeScan DetectEdges(const ChannelSource& x) {
  EdgeScan scan;
  scan.noise_rms = DifferenceNoise(x);
  // 8 σ keeps noise out (a false edge per ~10¹⁵ samples); the floor keeps digital silence and
  // dither out of a clean recording.
  scan.threshold = std::max(8.0 * scan.noise_rms, 1e-3);
  // An hour of audio in parts on every core. A part is first scanned from its own start; where
  // the scan before it ended past that start (a step across the border), it is scanned again
  // from there, so the edges are those of one pass.
  constexpr std::int64_t kPartSamples = std::int64_t{1} << 22;
  const std::int64_t count = x.count();
  const std::int64_t parts = std::max<std::int64_t>(1, count / kPartSamples);
  std::vector<EdgeRange> ranges(static_cast<std::size_t>(parts));
  const auto start = [&](std::int64_t part) { return part == parts ? count : part * (count / parts); };
  core::ParallelFor(ranges.size(), core::HardwareThreads(), [&](std::size_t part) {
    const auto p = static_cast<std::int64_t>(part);
    ranges[part] = ScanPart(x, start(p), start(p + 1), scan.threshold);
  });
  std::int64_t resume = 0;
  for (std::int64_t p = 0; p < parts; ++p) {
    EdgeRange& range = ranges[static_cast<std::size_t>(p)];
    if (resume > start(p)) range = ScanPart(x, resume, start(p + 1), scan.threshold);
    scan.edges.insert(scan.edges.end(), range.edges.begin(), range.edges.end());
    resume = range.resume;
  }
  return scan;
}

int DetectPolarity(const std::vector<SyncEdge>& edges, double frame_period_samples) {
  // Spacing from an edge to the next edge of the opposite sign, by the sign of the first.
  std::vector<double> after_rising, after_falling;
  constexpr std::size_t kEnough = 20000;  // a few minutes of pulses settle the question
  for (std::size_t k = 0; k + 1 < edges.size(); ++k) {
    const SyncEdge &a = edges[k], &b = edges[k + 1];
    if ((a.height > 0) == (b.height > 0)) continue;
    const double gap = b.position - a.position;
    if (gap > 1.5 * frame_period_samples) continue;
    auto& bucket = a.height > 0 ? after_rising : after_falling;
    if (bucket.size() < kEnough) bucket.push_back(gap);
    if (after_rising.size() >= kEnough && after_falling.size() >= kEnough) break;
  }
  if (after_rising.empty() && after_falling.empty()) {
    // Lone edges only (e.g. very long pulses): the sign of the first one.
    return edges.empty() ? 0 : (edges.front().height > 0 ? 1 : -1);
  }
  if (after_falling.empty()) return 1;
  if (after_rising.empty()) return -1;
  return Median(after_rising) <= Median(after_falling) ? 1 : -1;
}

std::vector<double> LeadingEdges(const std::vector<SyncEdge>& edges, int polarity) {
  std::vector<double> leading;
  for (const SyncEdge& edge : edges)
    if ((edge.height > 0) == (polarity > 0)) leading.push_back(edge.position);
  return leading;
}

std::vector<std::vector<double>> GroupPulseTrains(const std::vector<double>& leading, double frame_period_samples,
                                                  int min_pulses) {
  std::vector<std::vector<double>> trains;
  std::vector<double> current;
  auto flush = [&] {
    if (static_cast<int>(current.size()) >= min_pulses) trains.push_back(current);
    current.clear();
  };
  for (double position : leading) {
    if (!current.empty()) {
      const double spacing = position - current.back();
      if (std::abs(spacing - frame_period_samples) > 0.15 * frame_period_samples) flush();
    }
    current.push_back(position);
  }
  flush();
  return trains;
}

std::vector<double> IsolatedPulses(const std::vector<SyncEdge>& edges, int polarity, double frame_period_samples,
                                   double isolation_samples) {
  std::vector<double> pulses;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const SyncEdge& edge = edges[k];
    if ((edge.height > 0) != (polarity > 0)) continue;
    if (k > 0 && edge.position - edges[k - 1].position < isolation_samples) continue;
    std::size_t next = k + 1;
    // Its own trailing edge may follow within a frame period.
    if (next < edges.size() && (edges[next].height > 0) != (polarity > 0) &&
        edges[next].position - edge.position < frame_period_samples)
      ++next;
    if (next < edges.size() && edges[next].position - edge.position < isolation_samples) continue;
    pulses.push_back(edge.position);
  }
  return pulses;
}

std::int64_t TimecodeToFrames(const std::string& timecode, int fps) {
  int h = 0, m = 0, s = 0, f = 0;
  char tail = 0;
  if (std::sscanf(timecode.c_str(), "%d:%d:%d%*[:;.]%d%c", &h, &m, &s, &f, &tail) != 4) return -1;
  if (h < 0 || h > 23 || m < 0 || m > 59 || s < 0 || s > 59 || f < 0 || f >= fps) return -1;
  return ((static_cast<std::int64_t>(h) * 60 + m) * 60 + s) * fps + f;
}

}  // namespace facecap::prep

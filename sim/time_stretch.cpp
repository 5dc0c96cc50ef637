#include "sim/time_stretch.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/options.h"

namespace facecap::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

void CheckBounds(std::span<const std::int64_t> bounds, const char* name) {
  if (bounds.size() < 2) throw Error(std::string("time stretch: ") + name + " has " + std::to_string(bounds.size()) +
                                     " entries; expected at least 2 (the start and end of one segment)");
  if (bounds.front() != 0)
    throw Error(std::string("time stretch: ") + name + "[0] = " + std::to_string(bounds.front()) + "; expected 0");
  for (std::size_t k = 1; k < bounds.size(); ++k)
    if (bounds[k] <= bounds[k - 1])
      throw Error(std::string("time stretch: ") + name + "[" + std::to_string(k) + "] = " + std::to_string(bounds[k]) +
                  "; expected > " + name + "[" + std::to_string(k - 1) + "] = " + std::to_string(bounds[k - 1]) +
                  " (every segment needs at least one sample)");
}

// Input position (samples, fractional) that output position `t` maps to: linear within each segment.
class TimeMap {
 public:
  TimeMap(std::span<const std::int64_t> in, std::span<const std::int64_t> out) : in_(in), out_(out) {}
  double operator()(double t) const {
    if (t <= 0) return t;
    if (t >= static_cast<double>(out_.back())) return static_cast<double>(in_.back()) + (t - static_cast<double>(out_.back()));
    while (segment_ + 1 < out_.size() - 1 && t >= static_cast<double>(out_[segment_ + 1])) ++segment_;
    while (segment_ > 0 && t < static_cast<double>(out_[segment_])) --segment_;
    const double o0 = static_cast<double>(out_[segment_]), o1 = static_cast<double>(out_[segment_ + 1]);
    const double i0 = static_cast<double>(in_[segment_]), i1 = static_cast<double>(in_[segment_ + 1]);
    return i0 + (t - o0) * (i1 - i0) / (o1 - o0);
  }

 private:
  std::span<const std::int64_t> in_, out_;
  mutable std::size_t segment_ = 0;  // frames ask in ascending order: the search starts where it left off
};

}  // namespace

void TimeStretchOptions::Check() const {
  CheckOption(std::isfinite(window_s) && window_s >= 0.005 && window_s <= 0.1, "time_stretch", "window_s", window_s,
              "must be in [0.005, 0.1]");
  CheckOption(std::isfinite(search_s) && search_s >= 0 && search_s <= window_s, "time_stretch", "search_s", search_s,
              "must be in [0, window_s]");
}

std::vector<float> StretchSegments(std::span<const float> input, double rate_hz,
                                   std::span<const std::int64_t> input_bounds,
                                   std::span<const std::int64_t> output_bounds, const TimeStretchOptions& options) {
  options.Check();
  CheckOption(std::isfinite(rate_hz) && rate_hz > 0, "time_stretch", "rate_hz", rate_hz, "must be > 0");
  CheckBounds(input_bounds, "input_bounds");
  CheckBounds(output_bounds, "output_bounds");
  if (input_bounds.size() != output_bounds.size())
    throw Error("time stretch: " + std::to_string(input_bounds.size()) + " input bounds but " +
                std::to_string(output_bounds.size()) + " output bounds; expected one output bound per input bound");
  if (input_bounds.back() != static_cast<std::int64_t>(input.size()))
    throw Error("time stretch: input_bounds ends at " + std::to_string(input_bounds.back()) + "; expected the input's " +
                std::to_string(input.size()) + " samples");

  const std::int64_t half = std::max<std::int64_t>(2, std::llround(0.5 * options.window_s * rate_hz));
  const std::int64_t n = 2 * half, hop = half;  // hop = n / 2: periodic Hann windows then sum to exactly 1
  const std::int64_t search = std::llround(options.search_s * rate_hz);
  const std::int64_t in_size = static_cast<std::int64_t>(input.size()), out_size = output_bounds.back();
  std::vector<double> window(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) window[static_cast<std::size_t>(i)] = 0.5 - 0.5 * std::cos(2 * kPi * i / n);
  auto at = [&](std::int64_t i) { return i >= 0 && i < in_size ? static_cast<double>(input[static_cast<std::size_t>(i)]) : 0.0; };

  std::vector<double> sum(static_cast<std::size_t>(out_size), 0.0), weight(static_cast<std::size_t>(out_size), 0.0);
  const TimeMap map(input_bounds, output_bounds);
  std::int64_t previous = 0;  // input start of the previous frame
  for (std::int64_t centre = 0; centre - half < out_size; centre += hop) {
    const std::int64_t nominal = std::llround(map(static_cast<double>(centre))) - half;
    std::int64_t start = nominal;
    if (centre > 0) {
      // The frame is taken from inside the input where it can be (no silence read in from beyond
      // its ends), then moved to where its first half — the part overlap-added onto the last
      // frame's second half — best matches the input that followed the last frame's first half
      // (exactly that second half's samples): the overlap then adds waveforms in phase.
      std::int64_t lo = nominal - search, hi = nominal + search;
      if (in_size >= n) {
        lo = std::clamp<std::int64_t>(lo, 0, in_size - n);
        hi = std::clamp<std::int64_t>(hi, 0, in_size - n);
      }
      start = std::clamp(nominal, lo, hi);
      const std::int64_t natural = previous + hop;
      double template_energy = 0.0;
      for (std::int64_t i = 0; i < half; ++i) template_energy += at(natural + i) * at(natural + i);
      if (template_energy > 1e-12 * static_cast<double>(half)) {
        double candidate_energy = 0.0;
        for (std::int64_t i = 0; i < half; ++i) candidate_energy += at(lo + i) * at(lo + i);
        double best = -2.0;
        for (std::int64_t candidate = lo; candidate <= hi; ++candidate) {
          if (candidate > lo) {  // slide the candidate's energy by one sample
            const double out = at(candidate - 1), in = at(candidate + half - 1);
            candidate_energy = std::max(0.0, candidate_energy - out * out + in * in);
          }
          double dot = 0.0;
          for (std::int64_t i = 0; i < half; ++i) dot += at(natural + i) * at(candidate + i);
          const double score = dot / std::sqrt(template_energy * candidate_energy + 1e-30);
          // Ties (silence, a pure tone's repeats) go to the candidate nearest the nominal place.
          if (score > best + 1e-9 ||
              (score > best - 1e-9 && std::abs(candidate - nominal) < std::abs(start - nominal))) {
            best = std::max(best, score);
            start = candidate;
          }
        }
      }
    }
    for (std::int64_t i = 0; i < n; ++i) {
      const std::int64_t out = centre - half + i;
      if (out < 0 || out >= out_size) continue;
      sum[static_cast<std::size_t>(out)] += window[static_cast<std::size_t>(i)] * at(start + i);
      weight[static_cast<std::size_t>(out)] += window[static_cast<std::size_t>(i)];
    }
    previous = start;
  }
  std::vector<float> output(static_cast<std::size_t>(out_size));
  for (std::size_t i = 0; i < output.size(); ++i)
    output[i] = static_cast<float>(weight[i] > 1e-9 ? sum[i] / weight[i] : 0.0);
  return output;
}

std::vector<float> TimeStretch(std::span<const float> input, double rate_hz, std::int64_t output_samples,
                               const TimeStretchOptions& options) {
  const std::int64_t in_bounds[] = {0, static_cast<std::int64_t>(input.size())};
  const std::int64_t out_bounds[] = {0, output_samples};
  return StretchSegments(input, rate_hz, in_bounds, out_bounds, options);
}

}  // namespace facecap::sim

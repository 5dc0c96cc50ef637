#pragma once
// Shared by the sync detectors (sync_detect.cpp, sync_ltc_decode.cpp): a window of a channel read
// from its ChannelSource, and small helpers. Internal to prep's sync.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "prep/sync_detect.h"

namespace facecap::prep::detail {

// A stretch of a channel of `count` samples starting at first(), read from its source into a buffer
// the caller lends (reused, so its pages are not fresh each time): the detectors index it by
// sample number and hold only a window of the channel.
class Window {
 public:
  Window(std::int64_t channel_count, std::vector<float>& storage) : count(channel_count), data_(storage) {}
  float operator[](std::int64_t i) const { return data_[static_cast<std::size_t>(i - first_)]; }
  std::int64_t first() const { return first_; }
  // Holds [from, to) of `source`, clipped to the channel; what it already holds of that is kept.
  void Hold(const ChannelSource& source, std::int64_t from, std::int64_t to) {
    from = std::clamp<std::int64_t>(from, 0, count);
    to = std::clamp<std::int64_t>(to, from, count);
    const std::int64_t kept_from = std::max(from, first_), kept_to = std::min(to, first_ + size_);
    std::int64_t read_from = from;
    if (kept_from == from && kept_to > kept_from) {
      std::memmove(data_.data(), data_.data() + (from - first_), static_cast<std::size_t>(kept_to - from) * sizeof(float));
      read_from = kept_to;
    }
    if (data_.size() < static_cast<std::size_t>(to - from)) data_.resize(static_cast<std::size_t>(to - from));
    if (to > read_from) source.Read(read_from, to - read_from, data_.data() + (read_from - from));
    first_ = from;
    size_ = to - from;
  }

  const std::int64_t count;

 private:
  std::vector<float>& data_;
  std::int64_t first_ = 0, size_ = 0;
};

constexpr std::int64_t kWindowSamples = std::int64_t{1} << 16;  // read at a time

inline double Median(std::vector<double>& values) {
  if (values.empty()) return 0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// Sub-sample crossing of `level` by x in [from, to], the one nearest `near`; NaN when none.
template <typename View>
double Crossing(const View& x, std::int64_t from, std::int64_t to, double level, double near) {
  double best = std::nan("");
  for (std::int64_t j = from; j < to; ++j) {
    const double a = x[j] - level, b = x[j + 1] - level;
    if ((a < 0) == (b < 0) || a == b) continue;
    const double position = static_cast<double>(j) + a / (a - b);
    if (std::isnan(best) || std::abs(position - near) < std::abs(best - near)) best = position;
  }
  return best;
}

}  // namespace facecap::prep::detail

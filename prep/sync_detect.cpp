#include "prep/sync_detect.h"

#include <ltc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "core/error.h"
#include "core/parallel.h"

namespace facecap::prep {
namespace {

// Samples [first(), end()) of a channel of `count` samples, read from its source into a buffer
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

// Level windows around an edge, in samples from the steepest difference. At 48 kHz the 8 kHz
// one-pole settles to 98 % within 3 samples, so levels 3..7 samples away are the flat parts.
constexpr std::int64_t kLevelNear = 3, kLevelFar = 7;
constexpr std::int64_t kMaxRun = 8;  // a band-limited step spans a few samples, not more

double Median(std::vector<double>& values) {
  if (values.empty()) return 0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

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

struct LtcDecoderDeleter {
  void operator()(LTCDecoder* decoder) const { ltc_decoder_free(decoder); }
};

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

namespace {

// The LTC front end (DecodeLtc). Bit-cell units unless named otherwise.
constexpr double kLevelCells = 8;         // trailing window of the slicer's mean and deviation
constexpr double kHysteresis = 0.5;       // slicer thresholds: mean ± this × deviation
constexpr double kOnset = 6;              // |x − mean| beyond this × deviation: louder signal starts
constexpr double kHalfLow = 0.35, kHalfHigh = 0.65, kFullLow = 0.8, kFullHigh = 1.2;
constexpr int kConfirmIntervals = 40;     // regular intervals before a stretch counts as code
constexpr double kWatchdogFrames = 3;     // regular code without a frame for this long: reset
constexpr std::int64_t kChunk = 4096;     // samples per libltc write
constexpr float kFed = 0.5f;              // level of the square wave libltc is fed

bool Regular(double cells) {
  return (cells >= kHalfLow && cells <= kHalfHigh) || (cells >= kFullLow && cells <= kFullHigh);
}

// One libltc decoder over one stretch of regular code, fed the slicer's square wave sample by
// sample (in chunks) from `Open` to `Close`.
class LtcStretch {
 public:
  LtcStretch(const Window& x, double rate_hz, int fps, std::vector<LtcFrame>& out)
      : x_(x), fps_(fps), bit_(rate_hz / (fps * 80.0)), frame_samples_(rate_hz / fps), out_(out),
        queue_(static_cast<int>(kChunk / frame_samples_) + 8) {}

  bool open() const { return decoder_ != nullptr; }
  // Samples fed without a frame coming out (since the last frame or the opening).
  std::int64_t unproductive() const { return next_ - progress_; }
  std::int64_t fed_to() const { return next_; }  // the next sample to feed

  // A fresh decoder whose first sample is `from` (a transition to `high`); `pending` (the square
  // wave since `from`) is fed. libltc turns the first transition it sees into a junk bit, which
  // would cost a frame that starts right at `from`; so it is first fed a clean preamble that ends
  // in a sync word whose last bit ends at `from`: a frame starting there then decodes.
  void Open(std::int64_t from, bool high, std::vector<float>& pending) {
    decoder_.reset(ltc_decoder_create(static_cast<int>(std::lround(frame_samples_)), queue_));
    std::vector<float> preamble = Preamble(high);
    ltc_decoder_write_float(decoder_.get(), preamble.data(), preamble.size(),
                            static_cast<ltc_off_t>(from - static_cast<std::int64_t>(preamble.size())));
    next_ = progress_ = start_ = from;
    Feed(pending);
  }
  void Feed(std::vector<float>& samples) {
    if (!decoder_ || samples.empty()) return;
    ltc_decoder_write_float(decoder_.get(), samples.data(), samples.size(), static_cast<ltc_off_t>(next_));
    next_ += static_cast<std::int64_t>(samples.size());
    samples.clear();
    Drain();
  }
  void Close(std::vector<float>& pending) {
    Feed(pending);
    decoder_.reset();
  }

 private:
  void Drain() {
    LTCFrameExt frame;
    SMPTETimecode time;
    while (ltc_decoder_read(decoder_.get(), &frame)) {
      progress_ = std::max<std::int64_t>(progress_, frame.off_end);  // the decoder is locked
      if (frame.reverse) continue;
      ltc_frame_to_time(&time, &frame.ltc, 0);
      char text[16];
      std::snprintf(text, sizeof text, "%02d:%02d:%02d:%02d", time.hours, time.mins, time.secs, time.frame);
      LtcFrame out;
      out.timecode = text;
      out.frame_number = TimecodeToFrames(text, fps_);
      if (out.frame_number < 0) continue;
      // libltc reports the frame when the transition that starts the next frame's bit 0 arrives
      // (off_end is the sample before it); that transition is one of the slicer's, so the start
      // is one nominal frame earlier (drift ≤ 100 ppm moves it < 0.2 samples).
      const double approximate = static_cast<double>(frame.off_end + 1) - frame_samples_;
      out.position = approximate;
      const auto from = static_cast<std::int64_t>(approximate - 2 * bit_);
      const auto to = static_cast<std::int64_t>(approximate + 2 * bit_);
      // The stretch's first transition is where the code came out of noise or a dropout, not a
      // clean edge between two code levels: such a start stays unrefined.
      if (from >= 0 && to + 1 < x_.count && approximate - static_cast<double>(start_) > bit_) {
        FACECAP_CHECK(from >= x_.first());  // within the front end's history
        float low = x_[from], high = x_[from];
        for (std::int64_t i = from; i <= to; ++i) low = std::min(low, x_[i]), high = std::max(high, x_[i]);
        const double snapped = Crossing(x_, from, to, 0.5 * (low + high), approximate);
        if (!std::isnan(snapped) && std::abs(snapped - approximate) <= 0.25 * bit_)
          out.position = snapped, out.refined = true;
      }
      out_.push_back(std::move(out));
    }
  }

  // Eight 0 bits and the sync word (0011111111111101, oldest first) in biphase mark at the
  // nominal cell, its level after the last bit opposite to `high`.
  std::vector<float> Preamble(bool high) const {
    static constexpr int kBits[] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 1};
    constexpr int kCount = static_cast<int>(sizeof kBits / sizeof kBits[0]);
    std::vector<float> out;
    float level = kFed;
    for (int half = 0; half < 2 * kCount; ++half) {
      // A transition starts every cell, and the middle of a 1.
      if (half % 2 == 0 || kBits[half / 2] == 1) level = -level;
      const auto end = static_cast<std::size_t>(std::llround((half + 1) * 0.5 * bit_));
      out.resize(std::max(out.size(), end), level);
    }
    if ((level > 0) == high)
      for (float& v : out) v = -v;
    return out;
  }

  const Window& x_;
  int fps_;
  double bit_, frame_samples_;
  std::vector<LtcFrame>& out_;
  int queue_;
  std::unique_ptr<LTCDecoder, LtcDecoderDeleter> decoder_;
  std::int64_t next_ = 0, progress_ = 0, start_ = 0;
};

// The slicer and the stretch logic of DecodeLtc, one pass over the channel, read block by block.
class LtcFrontEnd {
 public:
  LtcFrontEnd(const ChannelSource& source, double rate_hz, int fps, std::vector<LtcFrame>& frames)
      : source_(source), x_(source.count(), storage_), bit_(rate_hz / (fps * 80.0)), frame_samples_(rate_hz / fps),
        window_(std::max<std::int64_t>(8, std::llround(kLevelCells * bit_))), stretch_(x_, rate_hz, fps, frames) {
    pending_.reserve(static_cast<std::size_t>(kChunk) + 1024);
    // What is looked at behind the current sample: the trailing level window, and a frame's start
    // (refined in Drain), reported up to a chunk of square wave after the transition that ended it
    // (or after a confirmed candidate's ≤ kConfirmIntervals + 2 cells), one frame earlier.
    history_ = 2 * (kChunk + std::llround(frame_samples_) + window_) + std::llround(4 * kConfirmIntervals * bit_) + 64;
  }

  void Run() {
    // Running sums over the trailing window, recomputed now and then so that rounding does not
    // accumulate over an hour of audio.
    double sum = 0, sum2 = 0;
    const double inverse_window = 1.0 / static_cast<double>(window_);
    for (std::int64_t i = 0; i < x_.count; ++i) {
      if (i == block_end_) {
        block_end_ = std::min(x_.count, i + kWindowSamples);
        x_.Hold(source_, i - history_, block_end_);
      }
      const double v = x_[i];
      const std::int64_t n = std::min(i, window_);
      if (n >= 4) {
        // Squared comparisons: no square root per sample.
        const double inverse = n == window_ ? inverse_window : 1.0 / static_cast<double>(n);
        const double mean = sum * inverse;
        const double variance = std::max(0.0, sum2 * inverse - mean * mean);
        const double d = v - mean, d2 = d * d;
        const double h2 = std::max(kHysteresis * kHysteresis * variance, 1e-12);
        // The code's onset after quieter signal is a transition even when the slicer already
        // sits on that side (hiss left it there): without it a frame starting there is lost.
        const bool far = d2 > kOnset * kOnset * variance;
        const bool onset = far && !was_onset_;
        was_onset_ = far;
        if ((high_ ? d < 0 : d > 0) && d2 > h2) {
          const double level = mean + (high_ ? -1 : 1) * std::sqrt(h2);
          const double before = x_[i - 1];
          OnTransition(i, static_cast<double>(i - 1) + std::clamp((level - before) / (v - before), 0.0, 1.0), true);
        } else if (onset) {
          OnTransition(i, static_cast<double>(i), false);
        }
        peak_ = std::max(peak_, std::abs(d));
      }
      if (static_cast<double>(i - last_flip_at_) > kFullHigh * bit_ + 1) {  // a dropout or the end of the code
        if (stretch_.open()) EndStretch(high_);
        buffering_ = false;
        pending_.clear();
      }
      if (stretch_.open() || buffering_) {
        pending_.push_back(high_ ? kFed : -kFed);
        if (stretch_.open() && static_cast<std::int64_t>(pending_.size()) >= kChunk) stretch_.Feed(pending_);
      }
      sum += v, sum2 += v * v;
      if (i >= window_) {
        const double old = x_[i - window_];
        sum -= old, sum2 -= old * old;
      }
      if ((i & 0xFFFF) == 0xFFFF) {
        sum = sum2 = 0;
        for (std::int64_t j = std::max<std::int64_t>(0, i + 1 - window_); j <= i; ++j) sum += x_[j], sum2 += x_[j] * x_[j];
      }
    }
    if (stretch_.open()) EndStretch(high_);
  }

 private:
  struct Flip {
    std::int64_t at;  // first sample with the new state
    bool high;        // the new state
    double peak;      // largest |x − mean| in the interval that ended here
  };

  // A transition at sample i, sub-sample time t: to !high_ (`toggle`), or an onset on high_'s side.
  void OnTransition(std::int64_t i, double t, bool toggle) {
    const bool regular = have_flip_ && Regular((t - last_flip_) / bit_);
    const bool was_high = high_;
    if (toggle) high_ = !high_;
    if (stretch_.open()) {
      if (!regular) {
        EndStretch(was_high);
        StartCandidate(i);
      } else if (static_cast<double>(stretch_.unproductive()) > kWatchdogFrames * frame_samples_) {
        stretch_.Close(pending_);  // regular code but no frame: a stuck decoder; start afresh
        stretch_.Open(i, high_, pending_);
      }
    } else if (!regular) {
      StartCandidate(i);
    } else {
      candidate_.push_back({i, high_, peak_});
      if (static_cast<int>(candidate_.size()) > kConfirmIntervals) Confirm();
    }
    have_flip_ = true;
    last_flip_ = t;
    last_flip_at_ = i;
    peak_ = 0;
  }

  void StartCandidate(std::int64_t i) {
    pending_.clear();
    pending_from_ = i;
    candidate_.assign(1, {i, high_, 0.0});
    buffering_ = true;
  }

  // Enough regular intervals: the code starts at the first of them as loud as the code (a
  // chance-regular interval or two of hiss just before the onset would otherwise be taken for
  // code, and the decoder primed at the wrong transition would lose the first frame).
  void Confirm() {
    std::vector<double> peaks;
    for (std::size_t k = 1; k < candidate_.size(); ++k) peaks.push_back(candidate_[k].peak);
    const double loud = 0.35 * Median(peaks);
    std::size_t first = 0;
    while (first + 1 < candidate_.size() && candidate_[first + 1].peak < loud) ++first;
    const Flip start = candidate_[first];
    pending_.erase(pending_.begin(), pending_.begin() + (start.at - pending_from_));
    pending_from_ = start.at;
    stretch_.Open(start.at, start.high, pending_);
    candidate_.clear();
  }

  // The code stopped being regular after the transition at last_flip_at_ (to `last_high`). The
  // frame whose sync word ends there needs one more transition to be reported: in LTC the sync
  // word's last bit is a 1, so that transition is half a cell after the last; feed it (if the
  // code did not end a frame there, a half bit is junk that libltc drops).
  void EndStretch(bool last_high) {
    const std::int64_t at = last_flip_at_ + std::llround(0.5 * bit_);
    if (at >= stretch_.fed_to()) {
      const float value = last_high ? kFed : -kFed;
      pending_.resize(static_cast<std::size_t>(at + std::llround(bit_) - stretch_.fed_to()), value);
      for (std::size_t k = static_cast<std::size_t>(at - stretch_.fed_to()); k < pending_.size(); ++k) pending_[k] = -value;
    }
    stretch_.Close(pending_);
    pending_.clear();
  }

  const ChannelSource& source_;
  std::vector<float> storage_;
  Window x_;
  std::int64_t history_ = 0, block_end_ = 0;
  double bit_, frame_samples_;
  std::int64_t window_;
  LtcStretch stretch_;
  bool high_ = false, have_flip_ = false, buffering_ = false;
  double last_flip_ = 0;           // sub-sample time of the last transition
  std::int64_t last_flip_at_ = 0;  // its sample
  double peak_ = 0;                // largest |x − mean| since the last transition
  bool was_onset_ = false;         // the previous sample was far beyond the trailing level
  std::vector<Flip> candidate_;    // transitions of a stretch not yet confirmed
  std::vector<float> pending_;     // square wave not yet fed, from pending_from_
  std::int64_t pending_from_ = 0;
};

}  // namespace

std::vector<LtcFrame> DecodeLtc(const ChannelSource& x, double rate_hz, int fps) {
  std::vector<LtcFrame> frames;
  if (x.count() <= 0 || fps <= 0 || !(rate_hz > 0)) return frames;
  const double bit = rate_hz / (fps * 80.0);  // samples per bit cell
  const double frame_samples = rate_hz / fps;
  LtcFrontEnd(x, rate_hz, fps, frames).Run();

  // A start is trusted when it lies a whole number of frames from a neighbour's snapped start
  // (the encoder quantizes starts to ±1 sample; 100 ppm of drift allowed over the gap).
  const double tolerance = std::max(1.5, 0.1 * bit);
  auto consistent = [&](const LtcFrame& a, const LtcFrame& b) {
    const std::int64_t frames_apart = b.frame_number - a.frame_number;
    if (!a.refined || !b.refined || frames_apart < 1 || frames_apart > fps) return false;
    const double expected = static_cast<double>(frames_apart) * frame_samples;
    return std::abs(b.position - a.position - expected) < tolerance + 1e-4 * expected;
  };
  std::vector<bool> trusted(frames.size(), false);
  for (std::size_t k = 0; k < frames.size(); ++k)
    trusted[k] = (k > 0 && consistent(frames[k - 1], frames[k])) || (k + 1 < frames.size() && consistent(frames[k], frames[k + 1]));
  for (std::size_t k = 0; k < frames.size(); ++k) frames[k].refined = trusted[k];
  return frames;
}

std::vector<LtcRun> GroupLtcRuns(const std::vector<LtcFrame>& frames, double rate_hz, int fps) {
  constexpr std::size_t kLookBack = 4;  // runs a frame may join: the most recent few
  const double frame_samples = rate_hz / fps;
  std::vector<LtcRun> runs;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const LtcFrame& frame = frames[k];
    bool joined = false;
    for (std::size_t back = 0; back < kLookBack && back < runs.size() && !joined; ++back) {
      LtcRun& run = runs[runs.size() - 1 - back];
      const LtcFrame& last = frames[run.frames.back()];
      const std::int64_t frames_apart = frame.frame_number - last.frame_number;
      const double gap = frame.position - last.position;
      if (frames_apart < 1 ||
          std::abs(gap - static_cast<double>(frames_apart) * frame_samples) > 0.25 * frame_samples + 1e-4 * gap)
        continue;
      run.frames.push_back(k);
      run.last_frame = frame.frame_number;
      joined = true;
    }
    if (!joined) runs.push_back({{k}, frame.frame_number, frame.frame_number});
  }
  std::erase_if(runs, [](const LtcRun& run) { return run.frames.size() < 2; });
  std::sort(runs.begin(), runs.end(), [](const LtcRun& a, const LtcRun& b) { return a.frames.front() < b.frames.front(); });
  return runs;
}

}  // namespace facecap::prep

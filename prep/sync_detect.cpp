#include "prep/sync_detect.h"

#include <ltc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

namespace facecap::prep {
namespace {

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
double DifferenceNoise(const ChannelView& x) {
  if (x.count < 2) return 0;
  const std::int64_t step = std::max<std::int64_t>(1, x.count / 200000);
  std::vector<double> values;
  values.reserve(static_cast<std::size_t>(x.count / step + 1));
  for (std::int64_t i = 1; i < x.count; i += step) values.push_back(std::abs(static_cast<double>(x[i]) - x[i - 1]));
  return 1.4826 * Median(values);
}

double MeanOf(const ChannelView& x, std::int64_t from, std::int64_t to) {  // [from, to]
  double sum = 0;
  for (std::int64_t i = from; i <= to; ++i) sum += x[i];
  return sum / static_cast<double>(to - from + 1);
}

// Sub-sample crossing of `level` by x in [from, to], the one nearest `near`; NaN when none.
double Crossing(const ChannelView& x, std::int64_t from, std::int64_t to, double level, double near) {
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

}  // namespace

EdgeScan DetectEdges(const ChannelView& x) {
  EdgeScan scan;
  scan.noise_rms = DifferenceNoise(x);
  // 8 σ keeps noise out (a false edge per ~10¹⁵ samples); the floor keeps digital silence and
  // dither out of a clean recording.
  scan.threshold = std::max(8.0 * scan.noise_rms, 1e-3);
  const double threshold = scan.threshold;
  for (std::int64_t i = kLevelFar + 1; i + kLevelFar + kMaxRun < x.count; ++i) {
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
    scan.edges.push_back({position, static_cast<float>(height)});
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

std::vector<LtcFrame> DecodeLtc(const ChannelView& x, double rate_hz, int fps) {
  std::vector<LtcFrame> frames;
  if (x.count <= 0 || fps <= 0) return frames;
  // One block is ≤ 1 s, so it completes at most `fps` + 1 frames: the queue must hold them all
  // or libltc silently overwrites the oldest.
  const auto block = static_cast<std::int64_t>(std::min(rate_hz, 48000.0));
  const int queue = fps + 8;
  std::unique_ptr<LTCDecoder, LtcDecoderDeleter> decoder(
      ltc_decoder_create(static_cast<int>(std::lround(rate_hz / fps)), queue));
  if (!decoder) return frames;
  std::vector<float> buffer(static_cast<std::size_t>(block));
  const double bit = rate_hz / (fps * 80.0);  // samples per bit cell
  LTCFrameExt frame;
  SMPTETimecode time;
  for (std::int64_t at = 0; at < x.count; at += block) {
    const std::int64_t n = std::min(block, x.count - at);
    for (std::int64_t i = 0; i < n; ++i) buffer[static_cast<std::size_t>(i)] = x[at + i];
    ltc_decoder_write_float(decoder.get(), buffer.data(), static_cast<std::size_t>(n), static_cast<ltc_off_t>(at));
    while (ltc_decoder_read(decoder.get(), &frame)) {
      if (frame.reverse) continue;
      ltc_frame_to_time(&time, &frame.ltc, 0);
      char text[16];
      std::snprintf(text, sizeof text, "%02d:%02d:%02d:%02d", time.hours, time.mins, time.secs, time.frame);
      LtcFrame out;
      out.timecode = text;
      out.frame_number = TimecodeToFrames(text, fps);
      if (out.frame_number < 0) continue;
      // Snap to the transition that starts bit 0: the nearest crossing of the local midpoint.
      const double approximate = static_cast<double>(frame.off_start);
      const auto from = static_cast<std::int64_t>(approximate - 2 * bit), to = static_cast<std::int64_t>(approximate + 2 * bit);
      out.position = approximate;
      if (from >= 0 && to + 1 < x.count) {
        float low = x[from], high = x[from];
        for (std::int64_t i = from; i <= to; ++i) low = std::min(low, x[i]), high = std::max(high, x[i]);
        const double snapped = Crossing(x, from, to, 0.5 * (low + high), approximate);
        if (!std::isnan(snapped) && std::abs(snapped - approximate) <= 0.25 * bit) out.position = snapped, out.refined = true;
      }
      frames.push_back(std::move(out));
    }
  }
  // The first frames after the start of the signal or a dropout can snap to the wrong transition
  // (libltc's estimate is then bits off): trust a start only when it is one LTC frame after the
  // previous frame's start, allowing the encoder's ±1 sample quantization.
  const double frame_samples = rate_hz / fps;
  for (std::size_t k = frames.size(); k-- > 0;) {
    const bool continuous = k > 0 && frames[k].frame_number == frames[k - 1].frame_number + 1 &&
                            std::abs(frames[k].position - frames[k - 1].position - frame_samples) < std::max(1.5, 0.1 * bit);
    frames[k].refined = frames[k].refined && continuous;
  }
  return frames;
}

}  // namespace facecap::prep

// DecodeLtc and GroupLtcRuns (sync_detect.h): SMPTE LTC through libltc, fed by the project's own
// slicer, and the runs its frames make.
#include <ltc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "core/error.h"
#include "prep/sync_detect.h"
#include "prep/sync_window.h"

namespace facecap::prep {
namespace {

using detail::Crossing;
using detail::kWindowSamples;
using detail::Median;
using detail::Window;

struct LtcDecoderDeleter {
  void operator()(LTCDecoder* decoder) const { ltc_decoder_free(decoder); }
};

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

#pragma once
// Finding the tracker's sync signal in one audio channel: the edges of its pulses (sub-sample
// times, either polarity, after the recorder's band limit and AC coupling), pulse trains (one
// pulse per frame, one train per capture), isolated start/stop pulses, and SMPTE LTC frames
// (libltc). Pure signal processing: no files, no takes; the sync stage (sync_stage.h) matches what
// is found here to takes and fits the clock model.
//
// All positions are in audio samples of the scanned channel (double, sub-sample).
#include <cstdint>
#include <string>
#include <vector>

namespace facecap::prep {

// One channel of audio as the detectors read it: a window at a time, never whole (an hour of
// stereo session audio is 0.7 GB as PCM 16 and 1.4 GB as float; the detectors hold ~64 k
// samples per thread). prep/sync_channel.h reads a recording's channel from its file.
class ChannelSource {
 public:
  virtual ~ChannelSource() = default;
  virtual std::int64_t count() const = 0;  // samples in the channel
  // Samples [first, first + n), which lie in [0, count()), as float into `out`. Thread-safe.
  virtual void Read(std::int64_t first, std::int64_t n, float* out) const = 0;
};

// A channel of floats in memory, interleaved or not, without copying it.
class ChannelView final : public ChannelSource {
 public:
  // `stride`: floats between consecutive samples (= channel count when interleaved).
  ChannelView(const float* data, std::int64_t count, std::int64_t stride = 1)
      : data_(data), count_(count), stride_(stride) {}
  std::int64_t count() const override { return count_; }
  void Read(std::int64_t first, std::int64_t n, float* out) const override {
    for (std::int64_t i = 0; i < n; ++i) out[i] = data_[(first + i) * stride_];
  }

 private:
  const float* data_;
  std::int64_t count_, stride_;
};

// A step in the signal: where it crosses half its height, its signed height (full-scale units).
struct SyncEdge {
  double position = 0;  // samples, sub-sample accurate
  float height = 0;     // > 0 rising, < 0 falling
};

struct EdgeScan {
  std::vector<SyncEdge> edges;  // in time order
  double noise_rms = 0;         // robust (MAD) estimate of the sample-to-sample difference noise
  double threshold = 0;         // |difference| that starts an edge
};

// Every step of `channel` whose sample-to-sample difference exceeds max(8 × noise, 1e-3) becomes
// an edge (the noise from 200 000 differences spread over the channel). Its time is the linearly interpolated crossing of half the
// step between the local levels just before and just after it, which the AC coupling leaves
// intact (the 20 Hz high-pass moves the baseline by < 1 % over the 16 samples used) and which
// the 8 kHz low-pass delays by a constant ≈ 14 µs. O(n): the channel is read twice (noise, then
// edges), window by window, in parts on every core; the edges are those of one sequential pass.
EdgeScan DetectEdges(const ChannelSource& channel);

// The sign of the pulses' leading edges: +1 positive-going pulses, −1 inverted, 0 when there are
// no pulse-like edge pairs. Pulses are assumed shorter than half the spacing of their leading
// edges (tracker sync outputs are short pulses, the simulator's are 25 % of a frame), so the
// leading edge is the one followed soonest by an edge of the opposite sign.
int DetectPolarity(const std::vector<SyncEdge>& edges, double frame_period_samples);

// Leading-edge positions of the pulses of `polarity` (edges of the other sign are dropped).
std::vector<double> LeadingEdges(const std::vector<SyncEdge>& edges, int polarity);

// Runs of leading edges spaced one frame period apart (±15 %); a longer spacing starts a new run.
// Runs shorter than `min_pulses` are dropped. A missed or extra pulse therefore splits a capture,
// which the stage then reports as a frame-count mismatch rather than guessing.
std::vector<std::vector<double>> GroupPulseTrains(const std::vector<double>& leading, double frame_period_samples,
                                                  int min_pulses);

// Isolated pulses: leading edges with no other edge (of either sign, apart from their own
// trailing edge within one frame period) closer than `isolation_samples`. Consecutive isolated
// pulses pair up as (start, stop) of one capture.
std::vector<double> IsolatedPulses(const std::vector<SyncEdge>& edges, int polarity, double frame_period_samples,
                                   double isolation_samples);

// One decoded LTC frame: where bit 0 starts and its timecode as a frame count since 00:00:00:00.
struct LtcFrame {
  double position = 0;         // samples (refined, see DecodeLtc)
  std::int64_t frame_number = 0;
  std::string timecode;        // "HH:MM:SS:FF"
  // The start was snapped to a transition between two code levels and lies a whole number of
  // LTC frames (≤ 1 s) from a neighbouring frame's snapped start. Starts where the code came out
  // of noise or a dropout stay unrefined; the fit leaves unrefined frames out when it can.
  bool refined = false;
};

// Decodes SMPTE LTC at `fps` with libltc, so that bad signal costs only the frames it touches:
//  - A slicer turns the channel into transitions: hysteresis at ± half the standard deviation of
//    the trailing 8 bit cells around their mean (it follows level changes and either polarity),
//    plus an onset where the signal jumps above 6 such deviations (code starting after hiss).
//    Only stretches of ≥ 40 intervals that are each a half (0.35–0.65) or a whole (0.8–1.2) bit
//    cell count as code, starting at their first interval as loud as the code (≥ 0.35 × the
//    median peak); noise, speech, silence and dropouts do not. libltc never sees anything else:
//    fed noise, its bit-clock estimate collapses to a few samples, after which libltc 1.3's
//    silence guard ignores every real transition as "too long" and it never locks again — 20 ms
//    of hiss before the code used to lose the whole file.
//  - Each stretch gets a fresh decoder, fed the slicer's clean ±0.5 square wave (no 8-bit
//    quantization of weak codes, no overflow of loud ones), after a preamble ending in a sync
//    word at the stretch's first transition, so a frame starting there decodes too. A stretch
//    ends at the first irregular interval or when no transition comes for 1.2 cells; the frame
//    whose sync word ended just before then gets its closing transition fed (half a cell later:
//    a sync word ends in a 1), so it decodes too. A decoder that has been fed 3 frames of regular
//    code without reporting one is reset there.
//  - A frame's start is the transition that reported it (the one after its sync word) minus one
//    nominal frame — libltc's own start estimate can be bits off after a restart — snapped to the
//    nearest crossing of the local midpoint in the original signal within a quarter bit cell.
// Frames come back in audio order, without reverse frames and impossible timecodes. Cost: one pass
// (≈ 0.4 s per 10 min at 48 kHz), memory independent of the length.
std::vector<LtcFrame> DecodeLtc(const ChannelSource& channel, double rate_hz, int fps);

// A stretch of decoded LTC whose timecode advanced with the audio: every member is a whole number
// of frames after the previous one (within a quarter frame, plus 100 ppm of the gap), so a run
// survives dropouts but not a jump of the timecode (an LTC generator restarted at another time).
struct LtcRun {
  std::vector<std::size_t> frames;  // indices into the decoded frames, in audio order
  std::int64_t first_frame = 0, last_frame = 0;  // timecode frame numbers of the first and last
};

// Runs of ≥ 2 frames, in audio order. A frame that fits none of the last few runs starts a new
// one, so an isolated wrong timecode becomes a run of one and is dropped instead of splitting the
// run it sits in.
std::vector<LtcRun> GroupLtcRuns(const std::vector<LtcFrame>& frames, double rate_hz, int fps);

// Frames since midnight of "HH:MM:SS:FF" at `fps` (non-drop); -1 when the text is not a timecode.
std::int64_t TimecodeToFrames(const std::string& timecode, int fps);

}  // namespace facecap::prep

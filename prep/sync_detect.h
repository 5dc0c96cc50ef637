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

// One channel of an interleaved buffer, without copying it (a 1 h session file is ~1.4 GB as
// float; copying a channel out would double that).
struct ChannelView {
  const float* data = nullptr;
  std::int64_t count = 0;   // samples in the channel
  std::int64_t stride = 1;  // floats between consecutive samples (= channel count when interleaved)
  float operator[](std::int64_t i) const { return data[i * stride]; }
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

// Single pass over `channel`: every step whose sample-to-sample difference exceeds
// max(8 × noise, 1e-3) becomes an edge. Its time is the linearly interpolated crossing of half the
// step between the local levels just before and just after it, which the AC coupling leaves
// intact (the 20 Hz high-pass moves the baseline by < 1 % over the 16 samples used) and which
// the 8 kHz low-pass delays by a constant ≈ 14 µs. O(n), no allocation per sample.
EdgeScan DetectEdges(const ChannelView& channel);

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
  // The start was snapped to a transition and lies one LTC frame after the previous frame's.
  // libltc's estimate is within a fraction of a sample mid-stream but can be bits off for the
  // first frames after the signal starts or drops out; such frames stay unrefined and the fit
  // leaves them out.
  bool refined = false;
};

// Decodes SMPTE LTC at `fps` with libltc, feeding blocks of ≤ 1 s and draining the decoder's
// queue after each (it holds only the frames of one block). libltc's frame start is approximate
// (it is derived from the bit clock estimate), so each start is moved to the nearest zero crossing
// of the signal (every LTC bit starts with a transition) within a quarter bit cell (a mid-bit
// transition of a 1 bit is half a cell away, so a wider snap could pick it).
std::vector<LtcFrame> DecodeLtc(const ChannelView& channel, double rate_hz, int fps);

// Frames since midnight of "HH:MM:SS:FF" at `fps` (non-drop); -1 when the text is not a timecode.
std::int64_t TimecodeToFrames(const std::string& timecode, int fps);

}  // namespace facecap::prep

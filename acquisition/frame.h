#pragma once
// What every marker source delivers: one frame of labelled (or unlabelled) 3D points with the
// tracker's own numbering and clock, analog samples and timecode. Plain data, cheap to move.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace facecap::acq {

struct UnlabelledPoint {
  float x = 0, y = 0, z = 0;  // mm
  float residual = -1.0f;     // mm, −1 when unknown
  std::uint32_t id = 0;       // the tracker's trajectory id
};

struct AnalogBlock {
  std::uint32_t device_id = 0;
  std::uint32_t first_sample = 0;         // the device's running sample number
  std::uint32_t channel_count = 0;
  std::uint32_t samples_per_channel = 0;
  std::vector<float> samples;             // channel-major: channel c at [c·samples_per_channel …]
};

struct Timecode {
  enum class Kind : std::uint32_t { kSmpte = 0, kIrig = 1, kCameraTime = 2 } kind = Kind::kSmpte;
  std::uint32_t hi = 0, lo = 0;  // as on the wire (QTM RT component 17)
  // SMPTE fields from `lo`: hours bits 0–4, minutes 5–10, seconds 11–16, frame 17–21.
  int hours() const { return static_cast<int>(lo & 0x1f); }
  int minutes() const { return static_cast<int>((lo >> 5) & 0x3f); }
  int seconds() const { return static_cast<int>((lo >> 11) & 0x3f); }
  int frame() const { return static_cast<int>((lo >> 17) & 0x1f); }
  static Timecode Smpte(int hours, int minutes, int seconds, int frame);
};

struct Frame {
  std::uint32_t frame_number = 0;  // the tracker's frame counter
  std::int64_t timestamp_us = 0;   // the tracker's clock
  std::int64_t received_ns = 0;    // host monotonic clock (CLOCK_MONOTONIC) when the frame arrived
  // Labelled markers in the order of the source's marker names; NaN when missing. 3 per marker.
  std::vector<float> positions;
  std::vector<float> residuals;    // one per labelled marker, −1 when unknown/missing
  std::vector<UnlabelledPoint> unlabelled;
  std::vector<AnalogBlock> analog;
  std::vector<Timecode> timecodes;
};

}  // namespace facecap::acq

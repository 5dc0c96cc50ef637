#pragma once
// A take: one capture of markers (and the analog channels recorded with it) at a fixed rate.
//
// Storage follows the design's rule of contiguous matrices and no per-sample heap objects:
// positions are frames × (3·markers) floats, row-major so that one frame is one contiguous run
// (as in every marker file format), NaN where a marker is missing. Per-sample state lives in
// parallel frames × markers arrays.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/parameter_group.h"

namespace facecap::core {

using PointMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ResidualMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ByteMatrix = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Per-sample state bits. 0 means "no data" (the position is NaN).
enum SampleFlag : std::uint8_t {
  kMeasured = 1 << 0,  // came from the tracker
  kFilled = 1 << 1,    // value produced by gap filling
  kEdited = 1 << 2,    // changed by hand in the studio
  kInvalid = 1 << 3,   // present but not to be trusted (e.g. no head frame for this frame)
};

struct AnalogChannel {
  std::string name;
  std::string unit;         // e.g. "V"; empty when the file does not say
  std::string description;
  double rate_hz = 0.0;
  std::vector<float> samples;  // in physical units: (raw − offset) × gen_scale × scale
  // How the channel was stored as integers, kept so an int16 C3D writes it back the same way.
  double scale = 1.0;
  double offset = 0.0;
};

struct Event {
  std::string name;
  double time_s = 0.0;          // seconds from the start of the take's first frame
  std::string context;          // "Left", "Right", "General" or empty
  std::string description;
};

class Take {
 public:
  Take() = default;
  // Allocates `frames` × `names.size()` markers, all missing.
  Take(std::vector<std::string> names, std::int64_t frames, double rate_hz);

  // Shape ------------------------------------------------------------------------------------
  std::int64_t frame_count() const { return positions.rows(); }
  int marker_count() const { return static_cast<int>(marker_names.size()); }
  double duration_s() const { return rate_hz > 0 ? frame_count() / rate_hz : 0.0; }
  // Resizes every per-sample array to `frames`, keeping existing rows; new rows are missing.
  void ResizeFrames(std::int64_t frames);
  // Index of a marker by exact name, or -1.
  int FindMarker(const std::string& name) const;

  // Samples ----------------------------------------------------------------------------------
  Eigen::Map<Eigen::Vector3f> Position(std::int64_t frame, int marker) {
    return Eigen::Map<Eigen::Vector3f>(positions.row(frame).data() + 3 * marker);
  }
  Eigen::Map<const Eigen::Vector3f> Position(std::int64_t frame, int marker) const {
    return Eigen::Map<const Eigen::Vector3f>(positions.row(frame).data() + 3 * marker);
  }
  bool IsPresent(std::int64_t frame, int marker) const;
  // Marks a sample missing: NaN position, residual −1, no flags.
  void SetMissing(std::int64_t frame, int marker);
  // Gives markers a and b each other's sample at `frame`: position, residual, camera mask and flag
  // (a label swap, made by a tracker or undone by prep).
  void ExchangeSamples(std::int64_t frame, int a, int b);
  // Fraction of marker samples that are present, over all frames and markers.
  double PresentFraction() const;

  // Data (public on purpose: algorithms work on the matrices directly) -------------------------
  double rate_hz = 0.0;
  std::int64_t first_frame = 1;        // the file's number of row 0 (C3D/TRC count from 1)
  std::vector<std::string> marker_names;
  std::vector<std::string> marker_descriptions;  // empty or one per marker
  std::string point_unit = "mm";
  PointMatrix positions;     // frames × 3·markers, mm
  ResidualMatrix residuals;  // frames × markers, mm; −1 where missing or unknown
  ByteMatrix camera_masks;   // frames × markers; bit i = camera i+1 saw the marker (C3D has 7)
  ByteMatrix flags;          // frames × markers; SampleFlag bits

  std::vector<AnalogChannel> analog;
  std::vector<Event> events;
  // Free-form facts from the file header (TSV DESCRIPTION, TIME_STAMP, TRC keys, C3D manufacturer…).
  std::map<std::string, std::string> metadata;
  // C3D parameter groups facecap does not interpret, kept so a C3D → C3D round trip writes them back.
  std::vector<ParameterGroup> extra_groups;
};

// The same markers (names, frames) at bit-identical positions, a missing sample matching a missing
// one: what a recording of a served take must be.
bool SamePositions(const Take& a, const Take& b);

}  // namespace facecap::core

#pragma once
// What the graph pane (viewer/graph_pane.h) plots, computed without Qt so it can be tested and
// benchmarked on its own: one marker's x, y, z (mm) and speed (mm/s) over the take in the chosen
// frame of reference, and the drawable trace of such a series over the visible time range at a
// given number of pixel columns. Zoomed out, a trace is the min/max envelope of every column (each
// sample counts, none is skipped), so an hour-long take costs one pass over the visible samples
// and about two points per column to draw; zoomed in it is the samples themselves.
#include <cstdint>
#include <optional>
#include <vector>

#include "viewer/frame_geometry.h"
#include "viewer/take_document.h"

namespace facecap::viewer {

enum class GraphAxis : int { kX = 0, kY = 1, kZ = 2, kSpeed = 3 };
inline constexpr int kGraphAxisCount = 4;
const char* ToString(GraphAxis axis);  // "x", "y", "z", "speed"
const char* UnitOf(GraphAxis axis);    // "mm", "mm/s"

// The samples the graph reads: the head-frame copy when asked for and there, else the lab frame
// (as the 3D view and the timeline's curves fall back).
const core::Take& GraphSource(const TakeData& take, CoordinateFrame coordinates);

// Speed of `marker` at frame `f` (mm/s): the central difference |p(f+1) − p(f−1)| · rate / 2.
// NaN where f, f − 1 or f + 1 is missing, and at the take's first and last frame (no neighbour
// on one side), so a gap also breaks the speed curve next to it.
float SpeedAt(const core::Take& source, int marker, std::int64_t f);

// One marker's values along one axis for every frame of the take, NaN where missing, and its
// per-frame state (StateOf: lab flags, presence in the source) for the filled/edited marks.
struct MarkerSeries {
  int marker = -1;
  CoordinateFrame coordinates = CoordinateFrame::kLab;  // the frame actually used
  double rate_hz = 0.0;
  std::vector<float> values[kGraphAxisCount];
  std::vector<MarkerState> states;
  std::int64_t frames() const { return static_cast<std::int64_t>(states.size()); }
  // The value at frame f (NaN outside the take or where missing).
  float ValueAt(GraphAxis axis, std::int64_t f) const;
};
MarkerSeries ComputeMarkerSeries(const TakeData& take, int marker, CoordinateFrame coordinates);

// Which pixel column of `columns` spanning [t0_s, t1_s) the sample at `frame` falls in (may be
// outside [0, columns) for samples outside the range). The one rule both the envelope and its
// test use.
int SampleColumn(std::int64_t frame, double rate_hz, double t0_s, double t1_s, int columns);

// Per column of a visible range: the smallest and largest present value (NaN when the column has
// no present sample) and whether any sample there is missing, filled or edited.
struct ColumnEnvelope {
  std::vector<float> min, max;
  std::vector<std::uint8_t> marks;  // bits of kMarkMissing | kMarkFilled | kMarkEdited
  static constexpr std::uint8_t kMarkMissing = 1, kMarkFilled = 2, kMarkEdited = 4;
};
ColumnEnvelope ComputeEnvelope(const std::vector<float>& values, const std::vector<MarkerState>& states, double rate_hz,
                               double t0_s, double t1_s, int columns);

// A run of columns [first, end) whose samples include ones in `state` (missing, filled, edited).
struct ColumnRun {
  MarkerState state = MarkerState::kMissing;
  int first = 0, end = 0;
  bool operator==(const ColumnRun&) const = default;
};

// What one curve draws: points in (column, value) with x in columns from the range's start
// (fractional when zoomed in), broken into pieces at gaps, and the column runs of missing,
// filled and edited samples for the strips under the curves.
struct GraphTrace {
  struct Point {
    double x;
    float value;
  };
  std::vector<Point> points;
  std::vector<std::size_t> piece_starts;  // index into points where each unbroken piece begins
  std::vector<ColumnRun> runs;
  bool enveloped = false;  // more than one frame per column: min/max per column
  // The smallest and largest value drawn (nullopt when nothing is).
  std::optional<std::pair<float, float>> Limits() const;
  std::size_t piece_count() const { return piece_starts.size(); }
};
GraphTrace ComputeTrace(const MarkerSeries& series, GraphAxis axis, double t0_s, double t1_s, int columns);

// The value as the readouts print it: two decimals, "—" for a missing one.
std::string FormatGraphValue(float value);

// Tick positions for an axis from lo to hi with about `target_ticks` of them, on the 1, 2 or 5 ×
// 10^k step nearest (hi − lo) / target_ticks (the step in *step when given).
std::vector<double> NiceTicks(double lo, double hi, int target_ticks, double* step = nullptr);

}  // namespace facecap::viewer

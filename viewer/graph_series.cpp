#include "viewer/graph_series.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace facecap::viewer {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::uint8_t MarkOf(MarkerState state) {
  switch (state) {
    case MarkerState::kMissing: return ColumnEnvelope::kMarkMissing;
    case MarkerState::kFilled: return ColumnEnvelope::kMarkFilled;
    case MarkerState::kEdited: return ColumnEnvelope::kMarkEdited;
    default: return 0;
  }
}

// Adds columns [first, end) to the runs of every state whose mark bit is set.
void AddRunColumns(std::vector<ColumnRun>& runs, std::uint8_t marks, int first, int end) {
  for (MarkerState state : {MarkerState::kMissing, MarkerState::kFilled, MarkerState::kEdited}) {
    if (!(marks & MarkOf(state))) continue;
    // Runs of one state are appended in column order; the latest of that state is extended.
    auto last = std::find_if(runs.rbegin(), runs.rend(), [state](const ColumnRun& r) { return r.state == state; });
    if (last != runs.rend() && last->end >= first) last->end = std::max(last->end, end);
    else runs.push_back({state, first, end});
  }
}

}  // namespace

const char* ToString(GraphAxis axis) {
  switch (axis) {
    case GraphAxis::kX: return "x";
    case GraphAxis::kY: return "y";
    case GraphAxis::kZ: return "z";
    case GraphAxis::kSpeed: return "speed";
  }
  return "?";
}

const char* UnitOf(GraphAxis axis) { return axis == GraphAxis::kSpeed ? "mm/s" : "mm"; }

const core::Take& GraphSource(const TakeData& take, CoordinateFrame coordinates) {
  return coordinates == CoordinateFrame::kHead && take.HasHead() ? *take.head : take.lab;
}

float SpeedAt(const core::Take& source, int marker, std::int64_t f) {
  if (f <= 0 || f + 1 >= source.frame_count()) return kNaN;
  if (!source.IsPresent(f - 1, marker) || !source.IsPresent(f, marker) || !source.IsPresent(f + 1, marker)) return kNaN;
  const Eigen::Vector3d step = (source.Position(f + 1, marker) - source.Position(f - 1, marker)).cast<double>();
  return static_cast<float>(step.norm() * source.rate_hz / 2.0);
}

float MarkerSeries::ValueAt(GraphAxis axis, std::int64_t f) const {
  const auto& v = values[static_cast<int>(axis)];
  return f >= 0 && f < static_cast<std::int64_t>(v.size()) ? v[static_cast<std::size_t>(f)] : kNaN;
}

MarkerSeries ComputeMarkerSeries(const TakeData& take, int marker, CoordinateFrame coordinates) {
  MarkerSeries series;
  series.marker = marker;
  series.coordinates = coordinates == CoordinateFrame::kHead && take.HasHead() ? CoordinateFrame::kHead : CoordinateFrame::kLab;
  series.rate_hz = take.rate_hz();
  if (marker < 0 || marker >= take.lab.marker_count()) return series;
  const core::Take& source = GraphSource(take, coordinates);
  const std::int64_t frames = take.frames();
  const auto n = static_cast<std::size_t>(frames);
  for (auto& v : series.values) v.assign(n, kNaN);
  series.states.resize(n);
  for (std::int64_t f = 0; f < frames; ++f) {
    const bool present = source.IsPresent(f, marker);
    series.states[f] = StateOf(take.lab.flags(f, marker), present);
    if (!present) continue;
    for (int c = 0; c < 3; ++c) series.values[c][f] = source.positions(f, 3 * marker + c);
    series.values[3][f] = SpeedAt(source, marker, f);
  }
  return series;
}

namespace {

// The column coordinate of a frame, one expression for SampleColumn and the envelope's loop: a
// sample on a column boundary must land on the same side in both.
inline double ColumnX(std::int64_t frame, double rate_hz, double t0_s, double columns_per_s) {
  return (static_cast<double>(frame) / rate_hz - t0_s) * columns_per_s;
}

}  // namespace

int SampleColumn(std::int64_t frame, double rate_hz, double t0_s, double t1_s, int columns) {
  const double x = ColumnX(frame, rate_hz, t0_s, columns / (t1_s - t0_s));
  return static_cast<int>(std::floor(std::clamp(x, -1.0, static_cast<double>(columns))));
}

ColumnEnvelope ComputeEnvelope(const std::vector<float>& values, const std::vector<MarkerState>& states, double rate_hz,
                               double t0_s, double t1_s, int columns) {
  ColumnEnvelope out;
  columns = std::max(columns, 0);
  out.min.assign(static_cast<std::size_t>(columns), kNaN);
  out.max.assign(static_cast<std::size_t>(columns), kNaN);
  out.marks.assign(static_cast<std::size_t>(columns), 0);
  if (columns == 0 || !(t1_s > t0_s) || !(rate_hz > 0)) return out;
  const auto frames = static_cast<std::int64_t>(values.size());
  const double scale = columns / (t1_s - t0_s);
  // Column by column rather than a floor per sample: each column's frames are found from its
  // edge's time and then checked with ColumnX (SampleColumn's rule), so a frame on an edge lands
  // where SampleColumn puts it, and the inner loop is a plain min/max over the column's samples.
  auto x_of = [&](std::int64_t f) { return ColumnX(f, rate_hz, t0_s, scale); };
  auto first_at_or_after = [&](double x_edge, std::int64_t guess, std::int64_t lo) {
    std::int64_t f = std::clamp<std::int64_t>(guess, lo, frames);
    while (f > lo && x_of(f - 1) >= x_edge) --f;
    while (f < frames && x_of(f) < x_edge) ++f;
    return f;
  };
  auto guess_for = [&](double x_edge) {
    const double t = t0_s + x_edge / scale;
    return static_cast<std::int64_t>(std::clamp(std::ceil(t * rate_hz), -1.0, static_cast<double>(frames)));
  };
  std::uint8_t mark_of[5] = {};
  for (MarkerState state : {MarkerState::kMeasured, MarkerState::kFilled, MarkerState::kEdited, MarkerState::kInvalid, MarkerState::kMissing})
    mark_of[static_cast<int>(state)] = MarkOf(state);
  std::int64_t f = first_at_or_after(0.0, guess_for(0.0), 0);
  for (int c = 0; c < columns && f < frames; ++c) {
    const std::int64_t end = first_at_or_after(c + 1.0, guess_for(c + 1.0), f);
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    std::uint8_t marks = 0;
    for (; f < end; ++f) {
      marks |= mark_of[static_cast<int>(states[static_cast<std::size_t>(f)])];
      const float v = values[static_cast<std::size_t>(f)];
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    out.marks[c] = marks;
    if (hi >= lo) {
      out.min[c] = lo;
      out.max[c] = hi;
    }
  }
  return out;
}

std::optional<std::pair<float, float>> GraphTrace::Limits() const {
  if (points.empty()) return std::nullopt;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (const Point& p : points) {
    lo = std::min(lo, p.value);
    hi = std::max(hi, p.value);
  }
  return std::make_pair(lo, hi);
}

GraphTrace ComputeTrace(const MarkerSeries& series, GraphAxis axis, double t0_s, double t1_s, int columns) {
  GraphTrace trace;
  const auto& values = series.values[static_cast<int>(axis)];
  if (columns <= 0 || !(t1_s > t0_s) || !(series.rate_hz > 0) || values.empty()) return trace;
  const double rate = series.rate_hz;
  const double frames_per_column = (t1_s - t0_s) * rate / columns;
  trace.enveloped = frames_per_column > 1.0;
  if (trace.enveloped) {
    const ColumnEnvelope envelope = ComputeEnvelope(values, series.states, rate, t0_s, t1_s, columns);
    bool joinable = false;  // the previous column ended with a present sample and no gap
    for (int c = 0; c < columns; ++c) {
      const std::uint8_t marks = envelope.marks[c];
      if (marks) AddRunColumns(trace.runs, marks, c, c + 1);
      const bool missing = marks & ColumnEnvelope::kMarkMissing;
      if (!std::isfinite(envelope.min[c])) {
        joinable = false;
        continue;
      }
      // A column holding a gap stands alone, so the break shows however short the gap.
      if (!joinable || missing) trace.piece_starts.push_back(trace.points.size());
      trace.points.push_back({c + 0.5, envelope.min[c]});
      trace.points.push_back({c + 0.5, envelope.max[c]});
      joinable = !missing;
    }
    return trace;
  }
  // Zoomed in: every sample, one frame beyond each edge so the line reaches the plot's sides.
  const auto frames = static_cast<std::int64_t>(values.size());
  const std::int64_t f0 = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(t0_s * rate)) - 1, 0, frames);
  const std::int64_t f1 = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(t1_s * rate)) + 2, 0, frames);
  const double scale = columns / (t1_s - t0_s);
  auto x_of = [&](std::int64_t f) { return (static_cast<double>(f) / rate - t0_s) * scale; };
  bool pen_down = false;
  for (std::int64_t f = f0; f < f1; ++f) {
    const std::uint8_t marks = MarkOf(series.states[static_cast<std::size_t>(f)]);
    if (marks) {
      const int first = std::clamp(static_cast<int>(std::floor(x_of(f))), 0, columns);
      const int end = std::clamp(std::max(first + 1, static_cast<int>(std::ceil(x_of(f + 1)))), 0, columns);
      if (end > first) AddRunColumns(trace.runs, marks, first, end);
    }
    const float v = values[static_cast<std::size_t>(f)];
    if (!std::isfinite(v)) {
      pen_down = false;
      continue;
    }
    if (!pen_down) trace.piece_starts.push_back(trace.points.size());
    trace.points.push_back({x_of(f), v});
    pen_down = true;
  }
  return trace;
}

std::string FormatGraphValue(float value) {
  if (!std::isfinite(value)) return "\u2014";
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", static_cast<double>(value));
  return text;
}

std::vector<double> NiceTicks(double lo, double hi, int target_ticks, double* step_out) {
  std::vector<double> ticks;
  if (!(hi > lo) || target_ticks < 1) return ticks;
  const double raw = (hi - lo) / target_ticks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  // The 1, 2, 5 × 10^k step nearest the raw one (by ratio), so short plots still get numbers.
  double step = power;
  for (double m : {2.0, 5.0, 10.0})
    if (std::abs(std::log(m * power / raw)) < std::abs(std::log(step / raw))) step = m * power;
  if (step_out) *step_out = step;
  // k · step rather than a running sum, so the numbers stay round (0.4, not 0.4000000001).
  for (auto k = static_cast<std::int64_t>(std::ceil(lo / step - 1e-9)); k * step <= hi + 1e-9 * step; ++k)
    ticks.push_back(static_cast<double>(k) * step);
  return ticks;
}

}  // namespace facecap::viewer

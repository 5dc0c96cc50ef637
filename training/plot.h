#pragma once
// Small, deterministic chart renderer for the training report (line charts, grouped bar charts,
// heatmaps) drawn with OpenCV and encoded as PNG. OpenCV stays out of this header so callers do
// not inherit its include paths; charts are plain structs, rendering is a free function.
//
// Determinism: the same chart gives byte-identical PNG bytes (fixed fonts, no time stamps, fixed
// PNG settings), so report files can be compared between runs.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace facecap::train {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

// The i-th colour of a fixed 10-colour qualitative palette (Tableau 10), cycling.
Rgb PaletteColor(int i);

enum class LineStyle { kSolid, kDashed, kPoints };

struct Series {
  std::string name;                  // legend text; empty = not in the legend
  std::vector<double> x, y;          // same length; a non-finite x or y breaks the line there
  Rgb color;
  LineStyle style = LineStyle::kSolid;
  int thickness = 2;                 // pixels
};

// A reference line across the plot, e.g. the kept iteration (vertical) or the 99 % line (horizontal).
struct Marker {
  enum class Orientation { kVertical, kHorizontal };
  Orientation orientation = Orientation::kVertical;
  double value = 0.0;                // in data units of the axis it crosses
  std::string label;                 // drawn beside the line; may be empty
  Rgb color{90, 90, 90};
  // Where the label goes: vertical lines at the top (false) or bottom (true) of the plot;
  // horizontal lines above (false) or below (true) the line, flipped when it would leave the plot.
  bool label_low = false;
};

struct LineChart {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  std::vector<Marker> markers;
  // Logarithmic y axis (decade ticks): values <= 0 cannot be drawn and break the line like NaN.
  bool log_y = false;
  // Fixed axis ranges; unset = from the data (and markers), widened to nice tick values. With
  // only one end fixed, the other is still widened to a nice value.
  std::optional<double> x_min, x_max, y_min, y_max;
  int width = 800, height = 480;     // pixels, each >= 120
  double font_scale = 1.0;           // relative text size (small multiples use < 1)
  // Throws OptionsError naming the field: size >= 120 px, font_scale > 0, x and y of equal length,
  // thickness >= 1, a min below its max, log_y with positive fixed y limits.
  void Check() const;
};

struct BarChart {
  std::string title, y_label;
  std::vector<std::string> groups;   // categories along x (e.g. emotions)
  std::vector<std::string> series;   // bars within a group (e.g. methods), one legend entry each
  std::vector<Rgb> colors;           // one per series; empty = the palette
  Eigen::MatrixXd values;            // groups × series; NaN = no bar
  bool value_labels = true;          // print each bar's value above it
  int decimals = 2;
  int width = 900, height = 480;
  double font_scale = 1.0;
  // Throws OptionsError: values of size groups × series, colours empty or one per series,
  // size >= 120 px, decimals in [0, 6].
  void Check() const;
};

struct Heatmap {
  std::string title, x_label, y_label;
  std::vector<std::string> row_labels, col_labels;
  Eigen::MatrixXd values;            // rows × cols; NaN cells stay blank
  Rgb color{31, 119, 180};           // colour of the largest value; 0 (or the minimum) is white
  int decimals = 0;                  // digits printed in the cells
  int cell_size = 70;                // pixels, >= 20
  double font_scale = 1.0;
  // Throws OptionsError: labels matching the matrix size, cell_size >= 20, decimals in [0, 6].
  void Check() const;
};

// Nice axis ticks: steps of 1, 2 or 5 × 10^k covering [lo, hi] with about `target` intervals.
// `first`/`last` are the covered range (multiples of `step` enclosing lo and hi).
struct AxisTicks {
  double first = 0.0, last = 1.0, step = 0.2;
  std::vector<double> values;        // first, first + step, …, last
};
// lo == hi (or non-finite) gives a unit range around the value. Requires target >= 1.
AxisTicks NiceTicks(double lo, double hi, int target = 5);
// Decade ticks for a log axis over [lo, hi] (both > 0): powers of ten enclosing the range, with
// 2 and 5 × 10^k added when fewer than three decades are spanned.
AxisTicks LogTicks(double lo, double hi);

// Where a line chart's data lands in the image, for callers (and tests) that need to locate data.
struct ChartGeometry {
  int left = 0, top = 0, right = 0, bottom = 0;   // plot area in pixels (right/bottom inclusive)
  AxisTicks x_ticks, y_ticks;
  bool log_y = false;
  // Pixel coordinates (sub-pixel) of a data point; y grows downwards.
  double PixelX(double x) const;
  double PixelY(double y) const;
};
// Throws as LineChart::Check.
ChartGeometry LineChartGeometry(const LineChart& chart);

// PNG bytes of a chart. Throws as the chart's Check().
std::vector<unsigned char> RenderPng(const LineChart& chart);
std::vector<unsigned char> RenderPng(const BarChart& chart);
std::vector<unsigned char> RenderPng(const Heatmap& chart);
// Small multiples: the charts (each at its own size) tiled row by row, `columns` per row, on one
// white image. Throws OptionsError for columns < 1 or no charts.
std::vector<unsigned char> RenderGridPng(const std::vector<LineChart>& charts, int columns);

// Atomic write of PNG bytes (temporary file + rename); IoError on failure.
void WritePng(const std::vector<unsigned char>& png, const std::filesystem::path& path);

}  // namespace facecap::train

#include "training/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string_view>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/options.h"
#include "training/plot_canvas.h"

namespace facecap::train {
namespace {

using namespace plot_canvas;  // NOLINT: the drawing vocabulary of this file

std::string TickLabel(double value, const AxisTicks& ticks, bool log) {
  char buffer[64];
  if (log) {
    std::snprintf(buffer, sizeof buffer, "%g", value);
    return buffer;
  }
  const double magnitude = std::max(std::abs(ticks.first), std::abs(ticks.last));
  if (magnitude >= 1e6 || (magnitude > 0 && magnitude < 1e-4)) {
    std::snprintf(buffer, sizeof buffer, "%.3g", value);
    return buffer;
  }
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(ticks.step) + 1e-9)));
  return FormatNumber(value, decimals);
}

cv::Point Sub(double x, double y) {
  return cv::Point(static_cast<int>(std::lround(x * kSub)), static_cast<int>(std::lround(y * kSub)));
}

void SubLine(cv::Mat& image, double x0, double y0, double x1, double y1, const cv::Scalar& color, int thickness) {
  cv::line(image, Sub(x0, y0), Sub(x1, y1), color, thickness, cv::LINE_AA, kShift);
}

// Walks a polyline in pixel space drawing `on` pixels and skipping `off`, carrying the phase
// across vertices so the dash pattern does not restart at every data point.
class DashPen {
 public:
  DashPen(cv::Mat& image, cv::Scalar color, int thickness, double on, double off)
      : image_(image), color_(color), thickness_(thickness), on_(on), off_(off) {}
  void Reset() { phase_ = 0.0; }
  void Segment(double x0, double y0, double x1, double y1) {
    const double length = std::hypot(x1 - x0, y1 - y0);
    double s = 0.0;
    while (s < length) {
      const bool drawing = phase_ < on_;
      const double left = drawing ? on_ - phase_ : on_ + off_ - phase_;
      const double step = std::min(left, length - s);
      if (drawing) {
        const double a = s / length, b = (s + step) / length;
        SubLine(image_, x0 + a * (x1 - x0), y0 + a * (y1 - y0), x0 + b * (x1 - x0), y0 + b * (y1 - y0), color_,
                thickness_);
      }
      s += step;
      phase_ = std::fmod(phase_ + step, on_ + off_);
    }
  }

 private:
  cv::Mat& image_;
  cv::Scalar color_;
  int thickness_;
  double on_, off_, phase_ = 0.0;
};

bool Drawable(double x, double y, bool log_y) { return std::isfinite(x) && std::isfinite(y) && (!log_y || y > 0); }



// Ticks with fixed ends where given: the nice grid of the range, cut to the fixed limits.
AxisTicks FixedTicks(std::optional<double> fixed_lo, std::optional<double> fixed_hi, double data_lo, double data_hi,
                     int target) {
  double lo = fixed_lo.value_or(data_lo), hi = fixed_hi.value_or(data_hi);
  if (!(lo < hi)) fixed_lo ? hi = lo + 1.0 : lo = hi - 1.0;
  const AxisTicks nice = NiceTicks(lo, hi, target);
  if (!fixed_lo) lo = nice.first;
  if (!fixed_hi) hi = nice.last;
  AxisTicks ticks;
  ticks.first = lo;
  ticks.last = hi;
  ticks.step = nice.step;
  for (double v : nice.values) {
    if (v >= lo - 1e-9 * nice.step && v <= hi + 1e-9 * nice.step) ticks.values.push_back(v);
  }
  return ticks;
}

int LegendWidth(const std::vector<std::string>& names, Font font) {
  int width = 0;
  for (const std::string& name : names) width = std::max(width, name.empty() ? 0 : TextSize(name, font).width);
  return width == 0 ? 0 : width + 46;  // sample line 26 px + gaps
}

cv::Mat RenderLine(const LineChart& chart) {
  const ChartGeometry g = LineChartGeometry(chart);
  cv::Mat image(chart.height, chart.width, CV_8UC3, kWhite);
  const Font tick = TickFont(chart.font_scale), label = LabelFont(chart.font_scale);
  const Font title = TitleFont(chart.font_scale);

  // Grid and tick labels.
  const int tick_height = TextSize("0", tick).height;
  for (double v : g.x_ticks.values) {
    const int px = static_cast<int>(std::lround(g.PixelX(v)));
    cv::line(image, {px, g.top}, {px, g.bottom}, kGrid, 1);
    cv::line(image, {px, g.bottom}, {px, g.bottom + 4}, kAxis, 1);
    DrawText(image, TickLabel(v, g.x_ticks, false), px, g.bottom + 7, tick, kText, Align::kCenter);
  }
  for (double v : g.y_ticks.values) {
    const int py = static_cast<int>(std::lround(g.PixelY(v)));
    cv::line(image, {g.left, py}, {g.right, py}, kGrid, 1);
    cv::line(image, {g.left - 4, py}, {g.left, py}, kAxis, 1);
    DrawText(image, TickLabel(v, g.y_ticks, g.log_y), g.left - 7, py - tick_height / 2, tick, kText, Align::kRight);
  }
  DrawText(image, chart.title, (g.left + g.right) / 2, 8, title, kText, Align::kCenter);
  DrawText(image, chart.x_label, (g.left + g.right) / 2, g.bottom + 12 + tick_height, label, kText, Align::kCenter);
  DrawVerticalText(image, chart.y_label, 6 + TextSize("Ag", label).height / 2, (g.top + g.bottom) / 2, label);

  // Data, clipped to the plot area by drawing into its sub-image.
  const cv::Rect area(g.left, g.top, g.right - g.left + 1, g.bottom - g.top + 1);
  cv::Mat plot = image(area);
  auto px = [&](double x) { return g.PixelX(x) - g.left; };
  auto py = [&](double y) { return g.PixelY(y) - g.top; };
  for (const Marker& m : chart.markers) {
    DashPen pen(plot, ToScalar(m.color), 1, 6, 4);
    if (m.orientation == Marker::Orientation::kVertical) {
      const double x = px(m.value);
      pen.Segment(x, 0, x, area.height);
      DrawText(plot, m.label, static_cast<int>(x) + 4, m.label_low ? area.height - tick_height - 4 : 3, tick,
               ToScalar(m.color));
    } else {
      if (g.log_y && !(m.value > 0)) continue;
      const double y = py(m.value);
      pen.Segment(0, y, area.width, y);
      const int above = static_cast<int>(y) - tick_height - 3, below = static_cast<int>(y) + 4;
      int text_top = m.label_low ? below : above;
      if (text_top < 2 || text_top + tick_height > area.height - 2) text_top = m.label_low ? above : below;
      DrawText(plot, m.label, area.width - 4, text_top, tick, ToScalar(m.color), Align::kRight);
    }
  }
  for (const Series& s : chart.series) {
    const cv::Scalar color = ToScalar(s.color);
    const std::size_t n = s.x.size();
    DashPen pen(plot, color, s.thickness, 10, 6);
    for (std::size_t i = 0; i < n; ++i) {
      const bool ok = Drawable(s.x[i], s.y[i], g.log_y);
      if (!ok) {
        pen.Reset();
        continue;
      }
      const double x = px(s.x[i]), y = py(s.y[i]);
      if (s.style == LineStyle::kPoints) {
        cv::circle(plot, Sub(x, y), (3 + s.thickness) << kShift, color, cv::FILLED, cv::LINE_AA, kShift);
        continue;
      }
      const bool prev = i > 0 && Drawable(s.x[i - 1], s.y[i - 1], g.log_y);
      const bool next = i + 1 < n && Drawable(s.x[i + 1], s.y[i + 1], g.log_y);
      if (!prev && !next) {  // an isolated point between gaps would otherwise vanish
        cv::circle(plot, Sub(x, y), (1 + s.thickness) << kShift, color, cv::FILLED, cv::LINE_AA, kShift);
      }
      if (next) {
        const double x1 = px(s.x[i + 1]), y1 = py(s.y[i + 1]);
        if (s.style == LineStyle::kDashed) {
          pen.Segment(x, y, x1, y1);
        } else {
          SubLine(plot, x, y, x1, y1, color, s.thickness);
        }
      }
    }
  }
  cv::rectangle(image, {g.left, g.top}, {g.right, g.bottom}, kAxis, 1);

  // Legend in the right margin.
  int y = g.top;
  for (const Series& s : chart.series) {
    if (s.name.empty()) continue;
    const int x = g.right + 12, mid = y + tick_height / 2;
    const cv::Scalar color = ToScalar(s.color);
    if (s.style == LineStyle::kPoints) {
      cv::circle(image, {x + 13, mid}, 3 + s.thickness, color, cv::FILLED, cv::LINE_AA);
    } else if (s.style == LineStyle::kDashed) {
      DashPen pen(image, color, s.thickness, 7, 4);
      pen.Segment(x, mid, x + 26, mid);
    } else {
      cv::line(image, {x, mid}, {x + 26, mid}, color, s.thickness, cv::LINE_AA);
    }
    DrawText(image, s.name, x + 32, y, tick, kText);
    y += tick_height + 8;
  }
  return image;
}

cv::Mat RenderBar(const BarChart& chart) {
  chart.Check();
  cv::Mat image(chart.height, chart.width, CV_8UC3, kWhite);
  const Font tick = TickFont(chart.font_scale), label = LabelFont(chart.font_scale);
  const Font title = TitleFont(chart.font_scale);
  const int groups = static_cast<int>(chart.groups.size()), series = static_cast<int>(chart.series.size());
  double lo = 0.0, hi = 0.0;  // bars grow from zero, so zero is always on the axis
  for (Eigen::Index i = 0; i < chart.values.size(); ++i) {
    const double v = chart.values.data()[i];
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  if (hi == lo) hi = lo + 1.0;
  // Headroom so the value printed over the tallest bar stays inside the frame.
  const double room = chart.value_labels ? 0.08 * (hi - lo) : 0.0;
  const AxisTicks ticks = NiceTicks(lo < 0 ? lo - room : lo, hi > 0 ? hi + room : hi, std::clamp(chart.height / 80, 2, 10));
  int label_width = 0;
  for (double v : ticks.values) label_width = std::max(label_width, TextSize(TickLabel(v, ticks, false), tick).width);
  const int tick_height = TextSize("0", tick).height;
  const int left = 16 + TextSize("Ag", label).height + label_width;
  const int top = 20 + TextSize("Ag", title).height + tick_height;
  const int legend = LegendWidth(chart.series, tick);
  const int right = chart.width - 1 - std::max(12, legend + 8);
  const int bottom = chart.height - 1 - (2 * tick_height + 24);
  if (right - left < 20 || bottom - top < 20) throw OptionsError("BarChart.width/height too small for the labels");
  auto pixel_y = [&](double v) { return bottom - (v - ticks.first) / (ticks.last - ticks.first) * (bottom - top); };

  for (double v : ticks.values) {
    const int y = static_cast<int>(std::lround(pixel_y(v)));
    cv::line(image, {left, y}, {right, y}, kGrid, 1);
    DrawText(image, TickLabel(v, ticks, false), left - 7, y - tick_height / 2, tick, kText, Align::kRight);
  }
  DrawText(image, chart.title, (left + right) / 2, 8, title, kText, Align::kCenter);
  DrawVerticalText(image, chart.y_label, 6 + TextSize("Ag", label).height / 2, (top + bottom) / 2, label);
  const double slot = static_cast<double>(right - left) / std::max(groups, 1);
  const double bar = 0.8 * slot / std::max(series, 1);
  const int zero = static_cast<int>(std::lround(pixel_y(0.0)));
  for (int gi = 0; gi < groups; ++gi) {
    const double x0 = left + gi * slot + 0.1 * slot;
    for (int si = 0; si < series; ++si) {
      const double v = chart.values(gi, si);
      if (!std::isfinite(v)) continue;
      const Rgb rgb = chart.colors.empty() ? PaletteColor(si) : chart.colors[static_cast<std::size_t>(si)];
      const int a = static_cast<int>(std::lround(x0 + si * bar)), b = static_cast<int>(std::lround(x0 + (si + 1) * bar)) - 1;
      const int y = static_cast<int>(std::lround(pixel_y(v)));
      cv::rectangle(image, cv::Point(a, std::min(y, zero)), cv::Point(std::max(a, b), std::max(y, zero)),
                    ToScalar(rgb), cv::FILLED);
      if (chart.value_labels) {
        const int text_top = v >= 0 ? y - tick_height - 3 : y + 3;
        DrawText(image, FormatNumber(v, chart.decimals), (a + b) / 2, text_top, Font{0.36 * chart.font_scale, 1},
                 kText, Align::kCenter);
      }
    }
    DrawText(image, chart.groups[static_cast<std::size_t>(gi)], static_cast<int>(std::lround(left + (gi + 0.5) * slot)),
             bottom + 8, tick, kText, Align::kCenter);
  }
  cv::line(image, {left, zero}, {right, zero}, kAxis, 1);
  cv::rectangle(image, {left, top}, {right, bottom}, kAxis, 1);
  int y = top;
  for (int si = 0; si < series; ++si) {
    const Rgb rgb = chart.colors.empty() ? PaletteColor(si) : chart.colors[static_cast<std::size_t>(si)];
    cv::rectangle(image, {right + 12, y}, {right + 12 + 26, y + tick_height}, ToScalar(rgb), cv::FILLED);
    DrawText(image, chart.series[static_cast<std::size_t>(si)], right + 44, y, tick, kText);
    y += tick_height + 8;
  }
  return image;
}

}  // namespace

Rgb PaletteColor(int i) {
  static const Rgb kPalette[10] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},  {148, 103, 189},
                                   {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return kPalette[((i % 10) + 10) % 10];
}

void LineChart::Check() const {
  CheckOption(width >= kMinSize, "LineChart", "width", width, "must be >= 120");
  CheckOption(height >= kMinSize, "LineChart", "height", height, "must be >= 120");
  CheckOption(font_scale > 0, "LineChart", "font_scale", font_scale, "must be > 0");
  for (std::size_t i = 0; i < series.size(); ++i) {
    const std::string field = "series[" + std::to_string(i) + "]";
    CheckOption(series[i].x.size() == series[i].y.size(), "LineChart", field + ".y.size()", series[i].y.size(),
                "must equal x.size() = " + std::to_string(series[i].x.size()));
    CheckOption(series[i].thickness >= 1, "LineChart", field + ".thickness", series[i].thickness, "must be >= 1");
  }
  if (x_min && x_max) CheckOption(*x_min < *x_max, "LineChart", "x_min", *x_min, "must be < x_max");
  if (y_min && y_max) CheckOption(*y_min < *y_max, "LineChart", "y_min", *y_min, "must be < y_max");
  if (log_y && y_min) CheckOption(*y_min > 0, "LineChart", "y_min", *y_min, "must be > 0 with log_y");
  if (log_y && y_max) CheckOption(*y_max > 0, "LineChart", "y_max", *y_max, "must be > 0 with log_y");
}

void BarChart::Check() const {
  CheckOption(values.rows() == static_cast<Eigen::Index>(groups.size()), "BarChart", "values.rows()", values.rows(),
              "must equal groups.size() = " + std::to_string(groups.size()));
  CheckOption(values.cols() == static_cast<Eigen::Index>(series.size()), "BarChart", "values.cols()", values.cols(),
              "must equal series.size() = " + std::to_string(series.size()));
  CheckOption(colors.empty() || colors.size() == series.size(), "BarChart", "colors.size()", colors.size(),
              "must be 0 or series.size() = " + std::to_string(series.size()));
  CheckOption(width >= kMinSize, "BarChart", "width", width, "must be >= 120");
  CheckOption(height >= kMinSize, "BarChart", "height", height, "must be >= 120");
  CheckOption(decimals >= 0 && decimals <= 6, "BarChart", "decimals", decimals, "must be in [0, 6]");
  CheckOption(font_scale > 0, "BarChart", "font_scale", font_scale, "must be > 0");
}

void Heatmap::Check() const {
  CheckOption(values.rows() == static_cast<Eigen::Index>(row_labels.size()), "Heatmap", "values.rows()", values.rows(),
              "must equal row_labels.size() = " + std::to_string(row_labels.size()));
  CheckOption(values.cols() == static_cast<Eigen::Index>(col_labels.size()), "Heatmap", "values.cols()", values.cols(),
              "must equal col_labels.size() = " + std::to_string(col_labels.size()));
  CheckOption(cell_size >= 20, "Heatmap", "cell_size", cell_size, "must be >= 20");
  CheckOption(decimals >= 0 && decimals <= 6, "Heatmap", "decimals", decimals, "must be in [0, 6]");
  CheckOption(font_scale > 0, "Heatmap", "font_scale", font_scale, "must be > 0");
}

AxisTicks NiceTicks(double lo, double hi, int target) {
  FACECAP_CHECK(target >= 1);
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0.0, hi = 1.0;
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) {
    const double half = lo == 0.0 ? 0.5 : 0.5 * std::abs(lo);
    lo -= half, hi += half;
  }
  const double raw = (hi - lo) / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / magnitude;
  const double step = (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * magnitude;
  AxisTicks ticks;
  ticks.step = step;
  // The small slack keeps values that are a multiple of the step up to rounding on the tick.
  const double first_k = std::floor(lo / step + 1e-9), last_k = std::ceil(hi / step - 1e-9);
  ticks.first = first_k * step;
  ticks.last = last_k * step;
  for (double k = first_k; k <= last_k + 0.5; k += 1.0) {
    const double v = k * step;
    ticks.values.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return ticks;
}

AxisTicks LogTicks(double lo, double hi) {
  if (!(lo > 0) || !std::isfinite(lo)) lo = 1.0;
  if (!(hi > lo) || !std::isfinite(hi)) hi = lo * 10.0;
  const int e0 = static_cast<int>(std::floor(std::log10(lo) + 1e-9));
  int e1 = static_cast<int>(std::ceil(std::log10(hi) - 1e-9));
  if (e1 <= e0) e1 = e0 + 1;
  AxisTicks ticks;
  ticks.first = std::pow(10.0, e0);
  ticks.last = std::pow(10.0, e1);
  ticks.step = 10.0;  // a ratio on a log axis
  const bool minor = e1 - e0 < 3;
  for (int e = e0; e <= e1; ++e) {
    const double decade = std::pow(10.0, e);
    ticks.values.push_back(decade);
    if (minor && e < e1) {
      ticks.values.push_back(2 * decade);
      ticks.values.push_back(5 * decade);
    }
  }
  return ticks;
}

double ChartGeometry::PixelX(double x) const {
  return left + (x - x_ticks.first) / (x_ticks.last - x_ticks.first) * (right - left);
}

double ChartGeometry::PixelY(double y) const {
  const double t = log_y ? std::log(y / y_ticks.first) / std::log(y_ticks.last / y_ticks.first)
                         : (y - y_ticks.first) / (y_ticks.last - y_ticks.first);
  return bottom - t * (bottom - top);
}

ChartGeometry LineChartGeometry(const LineChart& chart) {
  chart.Check();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double x_lo = kInf, x_hi = -kInf, y_lo = kInf, y_hi = -kInf;
  for (const Series& s : chart.series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!Drawable(s.x[i], s.y[i], chart.log_y)) continue;
      x_lo = std::min(x_lo, s.x[i]), x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]), y_hi = std::max(y_hi, s.y[i]);
    }
  }
  for (const Marker& m : chart.markers) {
    if (!std::isfinite(m.value)) continue;
    if (m.orientation == Marker::Orientation::kVertical) {
      x_lo = std::min(x_lo, m.value), x_hi = std::max(x_hi, m.value);
    } else if (!chart.log_y || m.value > 0) {
      y_lo = std::min(y_lo, m.value), y_hi = std::max(y_hi, m.value);
    }
  }
  if (x_lo > x_hi) x_lo = 0.0, x_hi = 1.0;  // no data: an empty unit frame
  if (y_lo > y_hi) y_lo = chart.log_y ? 1.0 : 0.0, y_hi = chart.log_y ? 10.0 : 1.0;
  ChartGeometry g;
  g.log_y = chart.log_y;
  const int x_target = std::clamp(chart.width / 110, 2, 10), y_target = std::clamp(chart.height / 70, 2, 10);
  if (chart.x_min || chart.x_max) {
    g.x_ticks = FixedTicks(chart.x_min, chart.x_max, x_lo, x_hi, x_target);
  } else {
    g.x_ticks = NiceTicks(x_lo, x_hi, x_target);
  }
  if (chart.log_y) {
    if (chart.y_min && chart.y_max) {
      g.y_ticks = LogTicks(*chart.y_min, *chart.y_max);
      g.y_ticks.first = *chart.y_min, g.y_ticks.last = *chart.y_max;
      std::erase_if(g.y_ticks.values,
                    [&](double v) { return v < *chart.y_min * (1 - 1e-9) || v > *chart.y_max * (1 + 1e-9); });
    } else {
      g.y_ticks = LogTicks(chart.y_min.value_or(y_lo), chart.y_max.value_or(y_hi));
    }
  } else if (chart.y_min || chart.y_max) {
    g.y_ticks = FixedTicks(chart.y_min, chart.y_max, y_lo, y_hi, y_target);
  } else {
    g.y_ticks = NiceTicks(y_lo, y_hi, y_target);
  }

  const Font tick = TickFont(chart.font_scale), label = LabelFont(chart.font_scale);
  int y_label_width = 0;
  for (double v : g.y_ticks.values) {
    y_label_width = std::max(y_label_width, TextSize(TickLabel(v, g.y_ticks, g.log_y), tick).width);
  }
  const int tick_height = TextSize("0", tick).height, label_height = TextSize("Ag", label).height;
  g.left = 12 + (chart.y_label.empty() ? 0 : label_height + 6) + y_label_width + 7;
  g.top = 14 + (chart.title.empty() ? 0 : TextSize("Ag", TitleFont(chart.font_scale)).height + 6);
  std::vector<std::string> names;
  for (const Series& s : chart.series) names.push_back(s.name);
  const int legend = LegendWidth(names, tick);
  g.right = chart.width - 1 - std::max(14, legend + 10);
  g.bottom = chart.height - 1 - (tick_height + 14 + (chart.x_label.empty() ? 0 : label_height + 6));
  if (g.right - g.left < 20 || g.bottom - g.top < 20) {
    throw OptionsError("LineChart.width/height = " + std::to_string(chart.width) + "x" + std::to_string(chart.height) +
                       " too small for its labels and legend");
  }
  return g;
}

std::vector<unsigned char> RenderPng(const LineChart& chart) { return Encode(RenderLine(chart)); }
std::vector<unsigned char> RenderPng(const BarChart& chart) { return Encode(RenderBar(chart)); }

std::vector<unsigned char> RenderGridPng(const std::vector<LineChart>& charts, int columns) {
  CheckOption(columns >= 1, "RenderGridPng", "columns", columns, "must be >= 1");
  if (charts.empty()) throw OptionsError("RenderGridPng: charts is empty; there is nothing to draw");
  const int n = static_cast<int>(charts.size()), rows = (n + columns - 1) / columns;
  std::vector<int> col_width(static_cast<std::size_t>(std::min(columns, n)), 0);
  std::vector<int> row_height(static_cast<std::size_t>(rows), 0);
  for (int i = 0; i < n; ++i) {
    auto& w = col_width[static_cast<std::size_t>(i % columns)];
    auto& h = row_height[static_cast<std::size_t>(i / columns)];
    w = std::max(w, charts[static_cast<std::size_t>(i)].width);
    h = std::max(h, charts[static_cast<std::size_t>(i)].height);
  }
  int width = 0, height = 0;
  for (int w : col_width) width += w;
  for (int h : row_height) height += h;
  cv::Mat image(height, width, CV_8UC3, kWhite);
  int y = 0;
  for (int r = 0; r < rows; ++r) {
    int x = 0;
    for (int c = 0; c < columns && r * columns + c < n; ++c) {
      const cv::Mat panel = RenderLine(charts[static_cast<std::size_t>(r * columns + c)]);
      panel.copyTo(image(cv::Rect(x, y, panel.cols, panel.rows)));
      x += col_width[static_cast<std::size_t>(c)];
    }
    y += row_height[static_cast<std::size_t>(r)];
  }
  return Encode(image);
}

void WritePng(const std::vector<unsigned char>& png, const std::filesystem::path& path) {
  io::WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace facecap::train

#include "training/plot.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "tests/test_support.h"

namespace facecap::train {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Rgb kRed{214, 39, 40};
const Rgb kBlue{31, 119, 180};

cv::Mat Decode(const std::vector<unsigned char>& png) {
  cv::Mat image = cv::imdecode(png, cv::IMREAD_COLOR);
  EXPECT_FALSE(image.empty()) << "PNG did not decode";
  return image;
}

bool Near(const cv::Vec3b& bgr, Rgb c, int tolerance) {
  return std::abs(bgr[2] - c.r) <= tolerance && std::abs(bgr[1] - c.g) <= tolerance && std::abs(bgr[0] - c.b) <= tolerance;
}

// True when a pixel within `radius` of (x, y) has colour `c` (anti-aliased lines blend at edges,
// so the nearest full-colour pixel may sit one pixel off the sub-pixel position).
bool ColorNear(const cv::Mat& image, double x, double y, Rgb c, int radius = 1, int tolerance = 12) {
  const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const int px = cx + dx, py = cy + dy;
      if (px < 0 || py < 0 || px >= image.cols || py >= image.rows) continue;
      if (Near(image.at<cv::Vec3b>(py, px), c, tolerance)) return true;
    }
  }
  return false;
}

bool IsNiceStep(double step) {
  const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  return std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9;
}

TEST(NiceTicks, KnownRanges) {
  AxisTicks t = NiceTicks(0.13, 9.7, 5);
  EXPECT_DOUBLE_EQ(t.step, 2.0);
  ASSERT_EQ(t.values.size(), 6u);
  for (std::size_t i = 0; i < t.values.size(); ++i) EXPECT_NEAR(t.values[i], 2.0 * i, 1e-12);

  t = NiceTicks(-3.2, 47.0, 5);
  EXPECT_DOUBLE_EQ(t.step, 10.0);
  EXPECT_DOUBLE_EQ(t.first, -10.0);
  EXPECT_DOUBLE_EQ(t.last, 50.0);

  t = NiceTicks(0.0012, 0.0087, 4);
  EXPECT_NEAR(t.step, 0.002, 1e-15);
  EXPECT_NEAR(t.first, 0.0, 1e-15);
  EXPECT_NEAR(t.last, 0.01, 1e-15);

  // Values already on the grid stay the ends (no extra empty interval from rounding).
  t = NiceTicks(0.0, 1.0, 5);
  EXPECT_DOUBLE_EQ(t.first, 0.0);
  EXPECT_DOUBLE_EQ(t.last, 1.0);
  EXPECT_EQ(t.values.size(), 6u);
  EXPECT_NEAR(t.values[3], 0.6, 1e-12);

  // Degenerate range: a unit-sized range around the value, still nice.
  t = NiceTicks(5.0, 5.0, 5);
  EXPECT_LE(t.first, 5.0);
  EXPECT_GE(t.last, 5.0);
  EXPECT_LT(t.first, t.last);
  EXPECT_TRUE(IsNiceStep(t.step));
}

TEST(NiceTicks, RandomRangesGiveNiceCoveringTicks) {
  auto rng = test::Rng(1);
  std::uniform_real_distribution<double> exponent(-6, 6), unit(-1, 1);
  for (int trial = 0; trial < 2000; ++trial) {
    const double scale = std::pow(10.0, exponent(rng));
    double lo = unit(rng) * scale, hi = unit(rng) * scale;
    if (lo > hi) std::swap(lo, hi);
    if (hi - lo < 1e-9 * scale) continue;
    const int target = 2 + trial % 8;
    const AxisTicks t = NiceTicks(lo, hi, target);
    ASSERT_TRUE(IsNiceStep(t.step)) << t.step;
    ASSERT_LE(t.first, lo);
    ASSERT_GE(t.last, hi);
    const int intervals = static_cast<int>(t.values.size()) - 1;
    ASSERT_GE(intervals, std::max(1, target / 3)) << lo << " " << hi << " target " << target;
    ASSERT_LE(intervals, 3 * target + 2) << lo << " " << hi << " target " << target;
    for (double v : t.values) {
      const double k = v / t.step;
      ASSERT_NEAR(k, std::round(k), 1e-6) << "tick " << v << " is not a multiple of " << t.step;
    }
  }
}

TEST(LogTicks, Decades) {
  AxisTicks t = LogTicks(0.03, 40.0);
  const std::vector<double> decades{0.01, 0.1, 1, 10, 100};
  ASSERT_EQ(t.values.size(), decades.size());
  for (std::size_t i = 0; i < decades.size(); ++i) EXPECT_NEAR(t.values[i], decades[i], 1e-12 * decades[i]);
  t = LogTicks(2.0, 30.0);  // two decades: 1, 2, 5, 10, 20, 50, 100
  const std::vector<double> minor{1, 2, 5, 10, 20, 50, 100};
  ASSERT_EQ(t.values.size(), minor.size());
  for (std::size_t i = 0; i < minor.size(); ++i) EXPECT_NEAR(t.values[i], minor[i], 1e-12 * minor[i]);
}

LineChart TwoLines() {
  LineChart chart;
  chart.title = "two lines";
  chart.x_label = "x";
  chart.y_label = "y";
  Series diagonal{"diagonal", {}, {}, kRed, LineStyle::kSolid, 3};
  Series flat{"flat", {}, {}, kBlue, LineStyle::kSolid, 3};
  for (int i = 0; i <= 10; ++i) {
    diagonal.x.push_back(i), diagonal.y.push_back(i);
    flat.x.push_back(i), flat.y.push_back(2.0);
  }
  chart.series = {diagonal, flat};
  return chart;
}

TEST(LineChart, SeriesPixelsLieWhereTheDataSays) {
  const LineChart chart = TwoLines();
  const ChartGeometry g = LineChartGeometry(chart);
  EXPECT_DOUBLE_EQ(g.x_ticks.first, 0.0);
  EXPECT_DOUBLE_EQ(g.x_ticks.last, 10.0);
  EXPECT_DOUBLE_EQ(g.y_ticks.first, 0.0);
  EXPECT_DOUBLE_EQ(g.y_ticks.last, 10.0);
  const cv::Mat image = Decode(RenderPng(chart));
  ASSERT_EQ(image.cols, chart.width);
  ASSERT_EQ(image.rows, chart.height);
  for (double x : {0.5, 3.3, 6.1, 8.7}) {
    EXPECT_TRUE(ColorNear(image, g.PixelX(x), g.PixelY(x), kRed)) << "diagonal missing at x = " << x;
    EXPECT_TRUE(ColorNear(image, g.PixelX(x), g.PixelY(2.0), kBlue)) << "flat line missing at x = " << x;
    // Nowhere else: well away from both lines there is no series colour.
    EXPECT_FALSE(ColorNear(image, g.PixelX(x), g.PixelY(x + 3.0 > 10 ? x - 3.0 : x + 3.0), kRed, 2, 60));
    EXPECT_FALSE(ColorNear(image, g.PixelX(x), g.PixelY(6.0 + x / 10), kBlue, 2, 60));
  }
  EXPECT_EQ(RenderPng(chart), RenderPng(chart)) << "rendering must be deterministic";
  const std::vector<unsigned char> png = RenderPng(chart);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  EXPECT_EQ(png[2], 'N');
  EXPECT_EQ(png[3], 'G');
}

TEST(LineChart, NaNBreaksTheLine) {
  LineChart chart;
  Series s{"", {}, {}, kRed, LineStyle::kSolid, 3};
  for (int i = 0; i <= 10; ++i) s.x.push_back(i), s.y.push_back(i == 5 ? kNaN : 5.0);
  chart.series = {s};
  chart.y_min = 0.0;
  chart.y_max = 10.0;
  const ChartGeometry g = LineChartGeometry(chart);
  const cv::Mat image = Decode(RenderPng(chart));
  for (double x : {1.5, 3.5, 6.5, 8.5}) EXPECT_TRUE(ColorNear(image, g.PixelX(x), g.PixelY(5.0), kRed)) << x;
  for (double x : {4.5, 5.0, 5.5}) EXPECT_FALSE(ColorNear(image, g.PixelX(x), g.PixelY(5.0), kRed, 1, 60)) << x;
}

TEST(LineChart, DashedLineHasGapsAndMarkersAreDrawn) {
  LineChart chart;
  chart.series = {Series{"dashed", {0, 10}, {5, 5}, kBlue, LineStyle::kDashed, 2}};
  chart.markers = {Marker{Marker::Orientation::kVertical, 7.0, "kept", kRed}};
  const ChartGeometry g = LineChartGeometry(chart);
  const cv::Mat image = Decode(RenderPng(chart));
  const int row = static_cast<int>(std::lround(g.PixelY(5.0)));
  int on = 0, total = 0;
  for (int x = static_cast<int>(g.PixelX(0.5)); x < static_cast<int>(g.PixelX(9.5)); ++x, ++total) {
    bool hit = false;
    for (int dy = -1; dy <= 1; ++dy) hit = hit || Near(image.at<cv::Vec3b>(row + dy, x), kBlue, 40);
    on += hit ? 1 : 0;
  }
  const double fraction = static_cast<double>(on) / total;
  EXPECT_GT(fraction, 0.45) << "dashes missing";
  EXPECT_LT(fraction, 0.85) << "no gaps between dashes";
  int marker_rows = 0;
  const double mx = g.PixelX(7.0);
  for (int y = g.top + 20; y < g.bottom; ++y) marker_rows += ColorNear(image, mx, y, kRed, 1, 60) ? 1 : 0;
  EXPECT_GT(marker_rows, (g.bottom - g.top - 20) / 3) << "vertical marker not drawn at x = 7";
}

TEST(LineChart, LogAxisPlacesDecadesEvenly) {
  LineChart chart;
  chart.log_y = true;
  chart.series = {Series{"", {0, 1, 2, 3}, {1, 10, 100, -1}, kRed, LineStyle::kPoints, 2}};
  const ChartGeometry g = LineChartGeometry(chart);
  EXPECT_DOUBLE_EQ(g.y_ticks.first, 1.0);
  EXPECT_DOUBLE_EQ(g.y_ticks.last, 100.0);
  EXPECT_NEAR(g.PixelY(10.0), 0.5 * (g.PixelY(1.0) + g.PixelY(100.0)), 1e-9);
  const cv::Mat image = Decode(RenderPng(chart));
  EXPECT_TRUE(ColorNear(image, g.PixelX(1.0), g.PixelY(10.0), kRed, 0, 5));
  EXPECT_TRUE(ColorNear(image, g.PixelX(2.0), g.PixelY(100.0), kRed, 2, 5));
}

TEST(LineChart, BadChartsGiveClearErrors) {
  LineChart chart;
  chart.series = {Series{"s", {0, 1, 2}, {0, 1}, kRed}};
  try {
    RenderPng(chart);
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_STREQ(e.what(), "LineChart.series[0].y.size() = 2 must equal x.size() = 3");
  }
  chart.series.clear();
  chart.width = 50;
  EXPECT_THROW(RenderPng(chart), OptionsError);
  chart.width = 800;
  chart.log_y = true;
  chart.y_min = -1.0;
  EXPECT_THROW(RenderPng(chart), OptionsError);
  EXPECT_THROW(RenderGridPng({}, 2), OptionsError);
  EXPECT_THROW(RenderGridPng({LineChart{}}, 0), OptionsError);
}

TEST(LineChart, EmptyChartStillRenders) {
  const cv::Mat image = Decode(RenderPng(LineChart{}));
  EXPECT_EQ(image.cols, 800);
  EXPECT_EQ(image.rows, 480);
}

TEST(GridPng, TilesPanels) {
  LineChart small = TwoLines();
  small.width = 300;
  small.height = 200;
  small.font_scale = 0.7;
  const cv::Mat image = Decode(RenderGridPng({small, small, small}, 2));
  EXPECT_EQ(image.cols, 600);
  EXPECT_EQ(image.rows, 400);
  // The third panel (second row, first column) holds the same pixels as a single rendering.
  const cv::Mat single = Decode(RenderPng(small));
  EXPECT_EQ(cv::norm(image(cv::Rect(0, 200, 300, 200)), single, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::countNonZero(255 - image(cv::Rect(300, 200, 300, 200)).reshape(1)), 0) << "empty cell must be white";
}

// Columns (x) whose pixels have exactly colour c, grouped into runs of adjacent columns.
std::vector<std::pair<int, int>> ColumnRuns(const cv::Mat& image, Rgb c, std::vector<int>& heights) {
  std::vector<std::pair<int, int>> runs;
  heights.clear();
  int start = -1, best = 0;
  for (int x = 0; x <= image.cols; ++x) {
    int count = 0;
    if (x < image.cols) {
      for (int y = 0; y < image.rows; ++y) count += Near(image.at<cv::Vec3b>(y, x), c, 0) ? 1 : 0;
    }
    if (count > 0 && start < 0) start = x, best = 0;
    if (count > 0) best = std::max(best, count);
    if (count == 0 && start >= 0) {
      runs.emplace_back(start, x - 1);
      heights.push_back(best);
      start = -1;
    }
  }
  return runs;
}

TEST(BarChart, BarHeightsFollowValues) {
  BarChart chart;
  chart.groups = {"happy", "sad"};
  chart.series = {"model", "baseline"};
  chart.values.resize(2, 2);
  chart.values << 1.0, 2.0, 3.0, 4.0;
  chart.colors = {kRed, kBlue};
  const cv::Mat image = Decode(RenderPng(chart));
  std::vector<int> red_h, blue_h;
  const auto red = ColumnRuns(image, kRed, red_h);
  const auto blue = ColumnRuns(image, kBlue, blue_h);
  ASSERT_GE(red.size(), 2u);   // two bars (+ the legend swatch, rightmost)
  ASSERT_GE(blue.size(), 2u);
  EXPECT_LT(red[0].second, blue[0].first) << "series order within a group";
  EXPECT_LT(blue[0].second, red[1].first) << "groups left to right";
  const double unit = red_h[0];  // value 1.0
  EXPECT_GT(unit, 30);
  EXPECT_NEAR(blue_h[0] / unit, 2.0, 0.05);
  EXPECT_NEAR(red_h[1] / unit, 3.0, 0.08);
  EXPECT_NEAR(blue_h[1] / unit, 4.0, 0.1);
  chart.values.resize(1, 2);
  EXPECT_THROW(RenderPng(chart), OptionsError);
}

TEST(Heatmap, CellShadesFollowValues) {
  Heatmap chart;
  chart.row_labels = chart.col_labels = {"happy", "sad"};
  chart.values.resize(2, 2);
  chart.values << 4, 0, 1, 2;
  chart.color = kBlue;
  chart.cell_size = 60;
  const cv::Mat image = Decode(RenderPng(chart));
  // The full colour marks the largest cell; its bounding box is one cell.
  int x0 = image.cols, y0 = image.rows, x1 = -1, y1 = -1;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      if (!Near(image.at<cv::Vec3b>(y, x), kBlue, 0)) continue;
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    }
  }
  ASSERT_GE(x1, 0) << "no cell has the full colour";
  EXPECT_NEAR(x1 - x0, 58, 1);
  EXPECT_NEAR(y1 - y0, 58, 1);
  const auto shade = [&](double t) {
    return Rgb{static_cast<std::uint8_t>(std::lround(255 + t * (kBlue.r - 255.0))),
               static_cast<std::uint8_t>(std::lround(255 + t * (kBlue.g - 255.0))),
               static_cast<std::uint8_t>(std::lround(255 + t * (kBlue.b - 255.0)))};
  };
  EXPECT_TRUE(Near(image.at<cv::Vec3b>(y0 + 3, x0 + 60 + 3), shade(0.0), 1)) << "value 0 is white";
  EXPECT_TRUE(Near(image.at<cv::Vec3b>(y0 + 60 + 3, x0 + 3), shade(0.25), 1)) << "value 1 of 4";
  EXPECT_TRUE(Near(image.at<cv::Vec3b>(y0 + 60 + 3, x0 + 60 + 3), shade(0.5), 1)) << "value 2 of 4";
  // The number is printed in the cell: white text on the dark cell.
  int text = 0;
  for (int y = y0 + 10; y < y1 - 10; ++y) {
    for (int x = x0 + 10; x < x1 - 10; ++x) text += Near(image.at<cv::Vec3b>(y, x), kBlue, 40) ? 0 : 1;
  }
  EXPECT_GT(text, 15) << "the cell value is not printed";
  chart.col_labels.pop_back();
  EXPECT_THROW(RenderPng(chart), OptionsError);
}

TEST(WritePng, WritesAReadableFile) {
  test::TempDir dir;
  WritePng(RenderPng(TwoLines()), dir / "chart.png");
  const cv::Mat image = cv::imread((dir / "chart.png").string(), cv::IMREAD_COLOR);
  EXPECT_EQ(image.cols, 800);
  EXPECT_THROW(WritePng(RenderPng(TwoLines()), dir / "missing" / "chart.png"), IoError);
}

}  // namespace
}  // namespace facecap::train

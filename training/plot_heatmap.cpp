// The confusion-matrix heatmap (plot.h); the line and bar charts are in plot.cpp.
#include "training/plot.h"
#include "training/plot_canvas.h"

namespace facecap::train {

using namespace plot_canvas;  // NOLINT: the drawing vocabulary of this file

std::vector<unsigned char> RenderPng(const Heatmap& chart) {
  chart.Check();
  const Font tick = TickFont(chart.font_scale), label = LabelFont(chart.font_scale);
  const Font title = TitleFont(chart.font_scale);
  const int rows = static_cast<int>(chart.values.rows()), cols = static_cast<int>(chart.values.cols());
  const int cell = chart.cell_size;
  int row_width = 0, col_width = 0;
  for (const auto& s : chart.row_labels) row_width = std::max(row_width, TextSize(s, tick).width);
  for (const auto& s : chart.col_labels) col_width = std::max(col_width, TextSize(s, tick).width);
  const int tick_height = TextSize("0", tick).height, label_height = TextSize("Ag", label).height;
  // Column labels are drawn under the cells, rotated when they do not fit a cell.
  const bool rotate = col_width > cell - 6;
  const int col_band = rotate ? col_width + 8 : tick_height + 8;
  const int left = 12 + (chart.y_label.empty() ? 0 : label_height + 8) + row_width + 8;
  const int top = 14 + (chart.title.empty() ? 0 : TextSize("Ag", title).height + 10);
  const int width = std::max(left + cols * cell + 16, TextSize(chart.title, title).width + 24);
  const int height = top + rows * cell + col_band + (chart.x_label.empty() ? 0 : label_height + 10) + 12;
  cv::Mat image(height, width, CV_8UC3, kWhite);

  double lo = 0.0, hi = 0.0;  // white is zero (or the minimum when values are negative)
  for (Eigen::Index i = 0; i < chart.values.size(); ++i) {
    const double v = chart.values.data()[i];
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double v = chart.values(r, c);
      const cv::Rect rect(left + c * cell, top + r * cell, cell, cell);
      if (!std::isfinite(v)) continue;
      const double t = hi > lo ? (v - lo) / (hi - lo) : 0.0;
      const cv::Scalar color(255 + t * (chart.color.b - 255.0), 255 + t * (chart.color.g - 255.0),
                             255 + t * (chart.color.r - 255.0));
      cv::rectangle(image, rect, color, cv::FILLED);
      const double luminance = 0.299 * color[2] + 0.587 * color[1] + 0.114 * color[0];
      const std::string text = FormatNumber(v, chart.decimals);
      const Font number{0.5 * chart.font_scale, 1};
      DrawText(image, text, rect.x + cell / 2, rect.y + (cell - TextSize(text, number).height) / 2, number,
               luminance < 140 ? kWhite : kText, Align::kCenter);
    }
    DrawText(image, chart.row_labels[static_cast<std::size_t>(r)], left - 8, top + r * cell + (cell - tick_height) / 2,
             tick, kText, Align::kRight);
  }
  for (int c = 0; c <= cols; ++c) cv::line(image, {left + c * cell, top}, {left + c * cell, top + rows * cell}, kAxis, 1);
  for (int r = 0; r <= rows; ++r) cv::line(image, {left, top + r * cell}, {left + cols * cell, top + r * cell}, kAxis, 1);
  for (int c = 0; c < cols; ++c) {
    const std::string& text = chart.col_labels[static_cast<std::size_t>(c)];
    const int cx = left + c * cell + cell / 2;
    if (rotate) {
      DrawVerticalText(image, text, cx, top + rows * cell + 6 + TextSize(text, tick).width / 2, tick);
    } else {
      DrawText(image, text, cx, top + rows * cell + 6, tick, kText, Align::kCenter);
    }
  }
  DrawText(image, chart.title, width / 2, 8, title, kText, Align::kCenter);
  DrawText(image, chart.x_label, left + cols * cell / 2, top + rows * cell + col_band + 4, label, kText, Align::kCenter);
  DrawVerticalText(image, chart.y_label, 8 + label_height / 2, top + rows * cell / 2, label);
  return Encode(image);
}

}  // namespace facecap::train

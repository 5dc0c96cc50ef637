#pragma once
// Drawing primitives shared by the chart renderers (plot.cpp, plot_heatmap.cpp): colours, the
// Hershey font with ASCII fallback, aligned and vertical text, number formatting, PNG encoding.
// Internal to training/; the public API is plot.h.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "training/plot.h"

namespace facecap::train::plot_canvas {

inline constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
inline const cv::Scalar kWhite(255, 255, 255);
inline const cv::Scalar kText(30, 30, 30);
inline const cv::Scalar kAxis(80, 80, 80);
inline const cv::Scalar kGrid(228, 228, 228);
inline constexpr int kMinSize = 120;
inline constexpr int kShift = 4;                      // sub-pixel bits for cv::line / cv::circle
inline constexpr double kSub = 1 << kShift;

inline cv::Scalar ToScalar(Rgb c) { return cv::Scalar(c.b, c.g, c.r); }

// Hershey fonts only have ASCII glyphs: every other UTF-8 sequence becomes one '?', so a label
// such as "sjuk\xC3\xA5" shows one placeholder rather than two.
inline std::string AsciiOnly(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      out.push_back(static_cast<char>(c));
    } else if ((c & 0xC0) != 0x80) {
      out.push_back('?');
    }
  }
  return out;
}

struct Font {
  double scale = 0.45;
  int thickness = 1;
};

inline cv::Size TextSize(const std::string& text, Font font) {
  int baseline = 0;
  cv::Size size = cv::getTextSize(AsciiOnly(text), kFont, font.scale, font.thickness, &baseline);
  size.height += baseline;
  return size;
}

enum class Align { kLeft, kCenter, kRight };

// Draws `text` with its box's top edge at `top` and x anchored by `align`.
inline void DrawText(cv::Mat& image, const std::string& text, int x, int top, Font font, const cv::Scalar& color,
              Align align = Align::kLeft) {
  if (text.empty()) return;
  int baseline = 0;
  const std::string ascii = AsciiOnly(text);
  const cv::Size size = cv::getTextSize(ascii, kFont, font.scale, font.thickness, &baseline);
  int left = x;
  if (align == Align::kCenter) left = x - size.width / 2;
  if (align == Align::kRight) left = x - size.width;
  cv::putText(image, ascii, cv::Point(left, top + size.height), kFont, font.scale, color, font.thickness, cv::LINE_AA);
}

// Text rotated 90° counter-clockwise, centred at (cx, cy): drawn into a white patch, rotated, and
// laid over the image by the darker pixel so the background stays untouched.
inline void DrawVerticalText(cv::Mat& image, const std::string& text, int cx, int cy, Font font) {
  if (text.empty()) return;
  const cv::Size size = TextSize(text, font);
  cv::Mat patch(size.height + 2, size.width + 2, CV_8UC3, kWhite);
  DrawText(patch, text, 1, 1, font, kText);
  cv::Mat rotated;
  cv::rotate(patch, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect target(cx - rotated.cols / 2, cy - rotated.rows / 2, rotated.cols, rotated.rows);
  const cv::Rect clipped = target & cv::Rect(0, 0, image.cols, image.rows);
  if (clipped.empty()) return;
  cv::Mat dst = image(clipped);
  cv::Mat src = rotated(cv::Rect(clipped.x - target.x, clipped.y - target.y, clipped.width, clipped.height));
  cv::min(dst, src, dst);
}

inline std::string FormatNumber(double value, int decimals) {
  if (std::abs(value) < 0.5 * std::pow(10.0, -decimals)) value = 0.0;  // never print "-0.00"
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

inline std::vector<unsigned char> Encode(const cv::Mat& image) {
  std::vector<unsigned char> png;
  // Fixed compression and strategy: the bytes depend on the pixels only.
  const std::vector<int> params{cv::IMWRITE_PNG_COMPRESSION, 6, cv::IMWRITE_PNG_STRATEGY,
                                cv::IMWRITE_PNG_STRATEGY_DEFAULT};
  if (!cv::imencode(".png", image, png, params)) throw Error("could not encode the chart as PNG");
  return png;
}

inline Font TickFont(double scale) { return Font{0.42 * scale, 1}; }
inline Font LabelFont(double scale) { return Font{0.5 * scale, 1}; }
inline Font TitleFont(double scale) { return Font{0.62 * scale, 1}; }

}  // namespace facecap::train::plot_canvas

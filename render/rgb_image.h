#pragma once
// An 8-bit RGB picture (rows top to bottom, 3 bytes a pixel): what the renderer produces, the
// video writer encodes and the contact sheet is made of. PNG in and out (through VTK's codec).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace facecap::render {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // width × height × 3, row 0 at the top

  RgbImage() = default;
  RgbImage(int w, int h) : width(w), height(h), pixels(static_cast<std::size_t>(w) * h * 3, 0) {}
  std::uint8_t* Pixel(int x, int y) { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * 3; }
  const std::uint8_t* Pixel(int x, int y) const {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * 3;
  }
};

// A rectangle of pixels, [x0, x1) × [y0, y1), clipped to the image by the functions that take it.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
// Mean Rec. 601 luma (0..255) over the box; NaN when the clipped box is empty.
double MeanLuma(const RgbImage& image, PixelBox box);
// Mean absolute difference per channel (0..255) between two images of one size over the box.
double MeanAbsDifference(const RgbImage& a, const RgbImage& b, PixelBox box);

// Copies `tile` into `canvas` with its top-left corner at (x, y), clipped.
void Paste(const RgbImage& tile, RgbImage& canvas, int x, int y);
// Fills the box with one colour, clipped.
void Fill(RgbImage& image, PixelBox box, std::uint8_t r, std::uint8_t g, std::uint8_t b);

// PNG bytes of the image.
std::string EncodePng(const RgbImage& image);
// Writes a PNG atomically (io::WriteFileAtomically). Throws IoError naming the path.
void WritePng(const RgbImage& image, const std::filesystem::path& path);
// Reads an 8-bit RGB or RGBA PNG (alpha dropped, grey expanded). Throws IoError / FormatError naming the path.
RgbImage ReadPng(const std::filesystem::path& path);

}  // namespace facecap::render

#include "render/rgb_image.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>

#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::render {
namespace {

PixelBox Clip(PixelBox box, int width, int height) {
  box.x0 = std::clamp(box.x0, 0, width);
  box.x1 = std::clamp(box.x1, 0, width);
  box.y0 = std::clamp(box.y0, 0, height);
  box.y1 = std::clamp(box.y1, 0, height);
  return box;
}

}  // namespace

double MeanLuma(const RgbImage& image, PixelBox box) {
  box = Clip(box, image.width, image.height);
  double sum = 0;
  std::int64_t count = 0;
  for (int y = box.y0; y < box.y1; ++y)
    for (int x = box.x0; x < box.x1; ++x) {
      const std::uint8_t* p = image.Pixel(x, y);
      sum += 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
      ++count;
    }
  return count > 0 ? sum / static_cast<double>(count) : std::numeric_limits<double>::quiet_NaN();
}

double MeanAbsDifference(const RgbImage& a, const RgbImage& b, PixelBox box) {
  FACECAP_CHECK(a.width == b.width && a.height == b.height);
  box = Clip(box, a.width, a.height);
  double sum = 0;
  std::int64_t count = 0;
  for (int y = box.y0; y < box.y1; ++y)
    for (int x = box.x0; x < box.x1; ++x)
      for (int c = 0; c < 3; ++c) {
        sum += std::abs(static_cast<int>(a.Pixel(x, y)[c]) - static_cast<int>(b.Pixel(x, y)[c]));
        ++count;
      }
  return count > 0 ? sum / static_cast<double>(count) : std::numeric_limits<double>::quiet_NaN();
}

void Paste(const RgbImage& tile, RgbImage& canvas, int x, int y) {
  const PixelBox box = Clip({x, y, x + tile.width, y + tile.height}, canvas.width, canvas.height);
  for (int row = box.y0; row < box.y1; ++row)
    std::memcpy(canvas.Pixel(box.x0, row), tile.Pixel(box.x0 - x, row - y), static_cast<std::size_t>(box.x1 - box.x0) * 3);
}

void Fill(RgbImage& image, PixelBox box, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  box = Clip(box, image.width, image.height);
  for (int y = box.y0; y < box.y1; ++y)
    for (int x = box.x0; x < box.x1; ++x) {
      std::uint8_t* p = image.Pixel(x, y);
      p[0] = r;
      p[1] = g;
      p[2] = b;
    }
}

std::string EncodePng(const RgbImage& image) {
  FACECAP_CHECK(image.width > 0 && image.height > 0);
  auto data = vtkSmartPointer<vtkImageData>::New();
  data->SetDimensions(image.width, image.height, 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  // VTK's rows run bottom to top.
  auto* out = static_cast<std::uint8_t*>(data->GetScalarPointer());
  const std::size_t row_bytes = static_cast<std::size_t>(image.width) * 3;
  for (int y = 0; y < image.height; ++y)
    std::memcpy(out + static_cast<std::size_t>(image.height - 1 - y) * row_bytes, image.Pixel(0, y), row_bytes);
  auto writer = vtkSmartPointer<vtkPNGWriter>::New();
  writer->SetInputData(data);
  writer->WriteToMemoryOn();
  writer->Write();
  vtkUnsignedCharArray* bytes = writer->GetResult();
  if (!bytes || bytes->GetNumberOfTuples() == 0) throw Error("PNG encoding failed (VTK's PNG writer returned nothing)");
  return std::string(reinterpret_cast<const char*>(bytes->GetPointer(0)), static_cast<std::size_t>(bytes->GetNumberOfTuples()));
}

void WritePng(const RgbImage& image, const std::filesystem::path& path) {
  io::WriteFileAtomically(path, EncodePng(image));
}

RgbImage ReadPng(const std::filesystem::path& path) {
  const std::string bytes = io::ReadFileBytes(path);
  auto reader = vtkSmartPointer<vtkPNGReader>::New();
  reader->SetMemoryBuffer(bytes.data());
  reader->SetMemoryBufferLength(static_cast<vtkIdType>(bytes.size()));
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  int dims[3] = {0, 0, 0};
  data->GetDimensions(dims);
  const int channels = data->GetNumberOfScalarComponents();
  if (dims[0] <= 0 || dims[1] <= 0 || data->GetScalarType() != VTK_UNSIGNED_CHAR || channels < 1 || channels > 4)
    throw FormatError(path.string(), {}, "an 8-bit PNG picture (VTK's PNG reader could not decode it)");
  RgbImage image(dims[0], dims[1]);
  const auto* in = static_cast<const std::uint8_t*>(data->GetScalarPointer());
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = in + (static_cast<std::size_t>(image.height - 1 - y) * image.width + x) * channels;
      std::uint8_t* q = image.Pixel(x, y);
      for (int c = 0; c < 3; ++c) q[c] = channels >= 3 ? p[c] : p[0];
    }
  return image;
}

}  // namespace facecap::render

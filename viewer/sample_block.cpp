#include "viewer/sample_block.h"

namespace facecap::viewer {

SampleBlock ReadBlock(const core::Take& take, std::vector<int> markers, std::int64_t first, std::int64_t frames) {
  SampleBlock block;
  block.markers = std::move(markers);
  block.first = first;
  block.frames = frames;
  const auto n = static_cast<Eigen::Index>(block.markers.size());
  block.positions.resize(frames, 3 * n);
  block.flags.resize(frames, n);
  for (std::int64_t f = 0; f < frames; ++f)
    for (Eigen::Index k = 0; k < n; ++k) {
      block.positions.row(f).segment<3>(3 * k) = take.Position(first + f, block.markers[k]).transpose();
      block.flags(f, k) = take.flags(first + f, block.markers[k]);
    }
  return block;
}

void WriteBlock(const SampleBlock& block, core::Take& take) {
  for (std::int64_t f = 0; f < block.frames; ++f)
    for (std::size_t k = 0; k < block.markers.size(); ++k) {
      const int m = block.markers[k];
      const std::int64_t row = block.first + f;
      take.Position(row, m) = block.positions.row(f).segment<3>(3 * k).transpose();
      take.flags(row, m) = block.flags(f, k);
      if (!take.IsPresent(row, m)) take.SetMissing(row, m);
    }
}

}  // namespace facecap::viewer

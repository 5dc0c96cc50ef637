#pragma once
// The samples of some markers over a frame range, as the cleaning edits compute them and the undo
// stack and the crash journal (viewer/edit_journal.h) keep them: plain data without Qt.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/take.h"

namespace facecap::viewer {

// The samples of some markers over frames [first, first + frames): positions and flags.
struct SampleBlock {
  std::vector<int> markers;
  std::int64_t first = 0, frames = 0;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> positions;  // frames × 3·markers
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> flags;  // frames × markers
};
SampleBlock ReadBlock(const core::Take& take, std::vector<int> markers, std::int64_t first, std::int64_t frames);
void WriteBlock(const SampleBlock& block, core::Take& take);

}  // namespace facecap::viewer

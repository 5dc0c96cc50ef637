#include "render/fap_playback.h"

#include <algorithm>
#include <cmath>

namespace facecap::render {

FapPlayback::FapPlayback(const core::FapSequence& sequence) : fps_(sequence.fps) {
  held_.resize(sequence.frame_count(), core::kFapCount);
  Eigen::Matrix<double, 1, core::kFapCount> current = Eigen::Matrix<double, 1, core::kFapCount>::Zero();
  for (std::int64_t f = 0; f < sequence.frame_count(); ++f) {
    for (int j = 0; j < core::kFapCount; ++j)
      if (sequence.mask(f, j) != 0) current[j] = sequence.values(f, j);
    held_.row(f) = current;
  }
}

std::int64_t FapPlayback::FrameAt(double time_s) const {
  if (frame_count() == 0) return 0;
  // A hair of tolerance so "1.2 s at 25 fps" is frame 30, not 29 from 1.2 × 25 = 29.999….
  const double k = std::floor(time_s * fps_ + 1e-6);
  return static_cast<std::int64_t>(std::clamp(k, 0.0, static_cast<double>(frame_count() - 1)));
}

}  // namespace facecap::render

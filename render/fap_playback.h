#pragma once
// A .fap stream as MPEG-4 players play it: a FAP that a frame does not send keeps the value it
// was last sent (neutral, 0, before its first), so streams that send only what changes — as
// other encoders' files do — play right, not as a face snapping back to neutral.
#include <cstdint>

#include <Eigen/Core>

#include "core/fap_sequence.h"
#include "face/face_deformer.h"

namespace facecap::render {

class FapPlayback {
 public:
  explicit FapPlayback(const core::FapSequence& sequence);

  std::int64_t frame_count() const { return held_.rows(); }
  double fps() const { return fps_; }
  double duration_s() const { return fps_ > 0 ? static_cast<double>(frame_count()) / fps_ : 0.0; }
  // The values shown in `frame` (0 ≤ frame < frame_count()).
  face::FapValues Frame(std::int64_t frame) const { return held_.row(frame).transpose(); }
  // The frame on screen at `time_s`: frame k shows from k / fps until (k + 1) / fps; times
  // before 0 give frame 0, times at or past the end the last frame.
  std::int64_t FrameAt(double time_s) const;

 private:
  double fps_ = 0.0;
  Eigen::Matrix<double, Eigen::Dynamic, core::kFapCount, Eigen::RowMajor> held_;
};

}  // namespace facecap::render

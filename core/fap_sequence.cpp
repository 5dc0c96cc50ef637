#include "core/fap_sequence.h"

namespace facecap::core {

FapSequence::FapSequence(std::int64_t frames, double rate) : fps(rate) {
  values.setZero(frames, kFapCount);
  mask.setZero(frames, kFapCount);
  viseme.assign(static_cast<size_t>(frames), VisemeFap{});
  expression.assign(static_cast<size_t>(frames), ExpressionFap{});
}

void FapSequence::Set(std::int64_t frame, int fap, double value) {
  values(frame, fap - 1) = value;
  mask(frame, fap - 1) = 1;
}

}  // namespace facecap::core

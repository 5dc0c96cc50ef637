#include "acquisition/marker_source.h"

#include "core/error.h"

namespace facecap::acq {

const char* ToString(SourceState state) {
  switch (state) {
    case SourceState::kConnecting: return "connecting";
    case SourceState::kStreaming: return "streaming";
    case SourceState::kStalled: return "stalled";
    case SourceState::kDisconnected: return "disconnected";
    case SourceState::kFinished: return "finished";
  }
  return "?";
}

}  // namespace facecap::acq

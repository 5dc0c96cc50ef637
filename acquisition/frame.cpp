#include "acquisition/frame.h"

namespace facecap::acq {

Timecode Timecode::Smpte(int hours, int minutes, int seconds, int frame) {
  Timecode timecode;
  timecode.kind = Kind::kSmpte;
  timecode.lo = static_cast<std::uint32_t>(hours & 0x1f) | static_cast<std::uint32_t>(minutes & 0x3f) << 5 |
                static_cast<std::uint32_t>(seconds & 0x3f) << 11 | static_cast<std::uint32_t>(frame & 0x1f) << 17;
  return timecode;
}

}  // namespace facecap::acq

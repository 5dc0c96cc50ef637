// libFuzzer target: the take journal reader (frames, events, audio blocks). Whatever the bytes,
// it either refuses them with a FormatError (nothing tells the stream) or returns every record
// whose checksum holds, skipping damaged stretches: the skipped ranges lie inside the input, in
// order and apart, and never overlap what was read; an audio block it accepts always has the
// header's channel count; a rebuilt header has a usable rate; reading is bounded by the input.
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include "acquisition/recorder/journal.h"
#include "core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    facecap::acq::JournalReadOptions options;
    options.max_record_bytes = 1u << 20;
    const facecap::acq::JournalContents contents = facecap::acq::ParseJournal(bytes, "fuzz.fcj", options);
    if (contents.valid_bytes > size) __builtin_trap();
    for (const auto& block : contents.audio_blocks)
      if (!contents.audio || block.channels != contents.audio->format.channels ||
          block.samples.size() != static_cast<std::size_t>(block.frames()) * static_cast<std::size_t>(block.channels))
        __builtin_trap();
    std::uint64_t previous_end = 0;
    for (const auto& skip : contents.skipped) {
      if (skip.begin < previous_end || skip.end <= skip.begin || skip.end > size || skip.records == 0) __builtin_trap();
      previous_end = skip.end;
    }
    if (contents.skipped_bytes() > size) __builtin_trap();
    if (!contents.skipped.empty() && contents.stop_reason.empty()) __builtin_trap();  // damage is always reported
    if (!contents.header_repair.empty() && !(std::isfinite(contents.description.rate_hz) && contents.description.rate_hz > 0))
      __builtin_trap();
  } catch (const facecap::Error&) {
  }
  return 0;
}

// libFuzzer target: the take journal reader (frames, events, audio blocks). Whatever the bytes,
// it either refuses the header with a FormatError or returns the records before the first damaged
// one; an audio block it accepts always has the header's channel count, and reading is bounded by
// the input (no record is decoded past the bytes that hold it).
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
  } catch (const facecap::Error&) {
  }
  return 0;
}

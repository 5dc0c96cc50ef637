// libFuzzer target: the C3D parser must reject any input with facecap::Error, never crash, hang
// or allocate without bound; what it accepts must serialise and parse again, to the same shape. The
// summary read (`facecap info`) must refuse what the parser refuses and count what it reads.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/log.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Corrupt group ids make the reader warn on every input; the logging would dominate the run.
  static const bool quiet = (facecap::Log().set_level(spdlog::level::off), true);
  (void)quiet;
  facecap::core::Take take;
  bool summarised = false;
  facecap::io::C3dSummary summary;
  try {
    summary = facecap::io::SummariseC3d(std::span(data, size), "fuzz.c3d");
    summarised = true;
  } catch (const facecap::Error&) {
  }
  try {
    take = facecap::io::ParseC3d(std::span(data, size), "fuzz.c3d");
  } catch (const facecap::Error&) {
    if (summarised) std::abort();
    return 0;
  }
  if (!summarised || summary.samples.frames != take.frame_count() ||
      summary.samples.PresentFraction() != take.PresentFraction() || summary.read.take.marker_names != take.marker_names)
    std::abort();
  // The reader's output may still be unwritable (e.g. rate 0, analog rate not a multiple): the
  // writer must say so with an Error. When it writes, the file must read back with the same shape.
  std::string again;
  try {
    again = facecap::io::SerializeC3d(take);
  } catch (const facecap::Error&) {
    return 0;
  }
  const facecap::core::Take back =
      facecap::io::ParseC3d(std::span(reinterpret_cast<const std::uint8_t*>(again.data()), again.size()), "again.c3d");
  if (back.frame_count() != take.frame_count() || back.marker_count() != take.marker_count() ||
      back.analog.size() != take.analog.size() || back.events.size() != take.events.size())
    std::abort();
  return 0;
}

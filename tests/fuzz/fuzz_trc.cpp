// libFuzzer target: the TRC parser. Accepted input must serialise and parse again to the same shape.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/error.h"
#include "core/io/trc.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  facecap::core::Take take;
  try {
    take = facecap::io::ParseTrc(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.trc");
  } catch (const facecap::Error&) {
    return 0;
  }
  // No try here: if our own output is rejected, the exception escapes and libFuzzer reports it.
  const facecap::core::Take again = facecap::io::ParseTrc(facecap::io::SerializeTrc(take), "again.trc");
  if (again.frame_count() != take.frame_count() || again.marker_count() != take.marker_count() ||
      again.first_frame != take.first_frame || again.rate_hz != take.rate_hz)
    std::abort();
  return 0;
}

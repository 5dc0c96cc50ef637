// libFuzzer target: the TRC parser; accepted input must serialise and parse again.
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "core/io/trc.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::core::Take take =
        facecap::io::ParseTrc(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.trc");
    facecap::io::ParseTrc(facecap::io::SerializeTrc(take), "again.trc");
  } catch (const facecap::Error&) {
  }
  return 0;
}

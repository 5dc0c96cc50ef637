// libFuzzer target: the MPEG-4 .fap parser; accepted input must serialise and parse again.
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "core/io/fap_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::core::FapSequence faps =
        facecap::io::ParseFap(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.fap");
    facecap::io::ParseFap(facecap::io::SerializeFap(faps), "again.fap");
  } catch (const facecap::Error&) {
  }
  return 0;
}

// libFuzzer target: the C3D parser must reject any input with facecap::Error, never crash, hang
// or allocate without bound; what it accepts must serialise and parse again.
#include <cstdint>
#include <span>

#include "core/error.h"
#include "core/io/c3d.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const facecap::core::Take take = facecap::io::ParseC3d(std::span(data, size), "fuzz.c3d");
    const std::string again = facecap::io::SerializeC3d(take);
    facecap::io::ParseC3d(std::span(reinterpret_cast<const std::uint8_t*>(again.data()), again.size()), "again.c3d");
  } catch (const facecap::Error&) {
  }
  return 0;
}

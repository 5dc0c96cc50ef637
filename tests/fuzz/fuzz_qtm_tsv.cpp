// libFuzzer target: QTM 3D and analog TSV parsers.
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "core/io/qtm_tsv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const facecap::core::Take take = facecap::io::ParseQtmTsv(text, "fuzz.tsv");
    facecap::io::ParseQtmTsv(facecap::io::SerializeQtmTsv(take), "again.tsv");
  } catch (const facecap::Error&) {
  }
  try {
    facecap::io::ParseQtmAnalogTsv(text, "fuzz_a.tsv");
  } catch (const facecap::Error&) {
  }
  return 0;
}

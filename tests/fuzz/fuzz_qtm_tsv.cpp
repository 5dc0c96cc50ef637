// libFuzzer target: QTM 3D and analog TSV parsers. Accepted input must serialise and parse again to
// the same shape: anything our writer emits, our reader must take back.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/error.h"
#include "core/io/qtm_tsv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  facecap::core::Take take;
  bool parsed = false;
  try {
    take = facecap::io::ParseQtmTsv(text, "fuzz.tsv");
    parsed = true;
  } catch (const facecap::Error&) {
  }
  if (parsed) {
    const facecap::core::Take again = facecap::io::ParseQtmTsv(facecap::io::SerializeQtmTsv(take), "again.tsv");
    if (again.frame_count() != take.frame_count() || again.marker_count() != take.marker_count() ||
        again.first_frame != take.first_frame || again.rate_hz != take.rate_hz)
      std::abort();
  }
  try {
    facecap::core::Take holder;
    holder.rate_hz = 1;
    holder.analog = facecap::io::ParseQtmAnalogTsv(text, "fuzz_a.tsv");
    const auto again = facecap::io::ParseQtmAnalogTsv(facecap::io::SerializeQtmAnalogTsv(holder), "again_a.tsv");
    if (again.size() != holder.analog.size()) std::abort();
    for (std::size_t c = 0; c < again.size(); ++c)
      if (again[c].samples.size() != holder.analog[c].samples.size()) std::abort();
  } catch (const facecap::FormatError& error) {
    // Only the first parse may reject the input; a rejection of our own output is a bug.
    if (error.path() == "again_a.tsv") std::abort();
  } catch (const facecap::Error&) {
  }
  return 0;
}

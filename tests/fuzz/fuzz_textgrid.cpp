// libFuzzer target: the TextGrid decoder, tokeniser and parser. Accepted input must serialise in
// every style and read back to exactly the grid the writer was given (gaps filled), which also
// exercises the writer, the UTF-16 encoder and the chronological merge.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/error.h"
#include "core/io/textgrid.h"
#include "core/io/textgrid_tiers.h"

namespace {

bool Same(const facecap::core::Annotation& a, const facecap::core::Annotation& b) {
  if (a.start_s != b.start_s || a.end_s != b.end_s || a.tiers.size() != b.tiers.size()) return false;
  for (std::size_t t = 0; t < a.tiers.size(); ++t) {
    const auto &x = a.tiers[t], &y = b.tiers[t];
    if (x.name != y.name || x.kind != y.kind || x.start_s != y.start_s || x.end_s != y.end_s ||
        x.intervals.size() != y.intervals.size() || x.points.size() != y.points.size())
      return false;
    for (std::size_t i = 0; i < x.intervals.size(); ++i)
      if (x.intervals[i].start_s != y.intervals[i].start_s || x.intervals[i].end_s != y.intervals[i].end_s ||
          x.intervals[i].label != y.intervals[i].label)
        return false;
    for (std::size_t i = 0; i < x.points.size(); ++i)
      if (x.points[i].time_s != y.points[i].time_s || x.points[i].label != y.points[i].label) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  facecap::core::Annotation annotation;
  try {
    annotation =
        facecap::io::ParseTextGrid(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.TextGrid");
  } catch (const facecap::Error&) {
    return 0;
  }
  // Whatever the reader accepts, the writer must be able to write and the reader to read back.
  const facecap::core::Annotation covered = facecap::io::labels::CoverTiers(annotation);
  for (auto style : {facecap::io::TextGridStyle::kLong, facecap::io::TextGridStyle::kShort,
                     facecap::io::TextGridStyle::kChronological}) {
    const facecap::core::Annotation again =
        facecap::io::ParseTextGrid(facecap::io::SerializeTextGrid(annotation, style), "again.TextGrid");
    if (!Same(covered, again)) std::abort();
  }
  return 0;
}

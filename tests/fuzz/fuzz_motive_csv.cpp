// libFuzzer target: the Motive CSV reader. Accepted input must give a consistent take: every
// per-sample array the shape of the positions, present samples finite and flagged measured,
// missing ones unflagged, a usable rate and first frame.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/error.h"
#include "core/io/motive_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  facecap::core::Take take;
  try {
    take = facecap::io::ParseMotiveCsv(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.csv");
  } catch (const facecap::Error&) {
    return 0;
  }
  if (!(take.rate_hz > 0) || take.first_frame < 1) std::abort();
  if (take.positions.cols() != 3 * take.marker_count() || take.flags.rows() != take.frame_count() ||
      take.flags.cols() != take.marker_count())
    std::abort();
  for (std::int64_t f = 0; f < take.frame_count(); ++f)
    for (int m = 0; m < take.marker_count(); ++m) {
      const bool present = take.IsPresent(f, m);
      if (present && (!take.Position(f, m).allFinite() || take.flags(f, m) != facecap::core::kMeasured)) std::abort();
      if (!present && take.flags(f, m) != 0) std::abort();
    }
  return 0;
}

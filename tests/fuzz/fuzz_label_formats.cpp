// libFuzzer target: HTK, MFA/praatio JSON and BAS Partitur parsers; the first byte picks one.
// Accepted input is written back in the same format and must read again to what that format
// holds (JSON exactly; HTK and BAS the same labelled segments at the same sample/unit times).
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/error.h"
#include "core/io/bas_partitur.h"
#include "core/io/htk_label.h"
#include "core/io/label_json.h"

namespace {

using facecap::core::Annotation;

// Compares the labelled intervals of tier `t`; `skip_empty` for HTK, which drops empty ones.
bool SameIntervals(const Annotation& a, const Annotation& b, std::size_t t, bool skip_empty) {
  if (a.tiers.size() <= t || b.tiers.size() <= t) return a.tiers.size() == b.tiers.size();
  std::vector<facecap::core::Interval> x, y;
  for (const auto& interval : a.tiers[t].intervals)
    if (!skip_empty || !interval.label.empty()) x.push_back(interval);
  for (const auto& interval : b.tiers[t].intervals)
    if (!skip_empty || !interval.label.empty()) y.push_back(interval);
  if (x.size() != y.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i].start_s != y[i].start_s || x[i].end_s != y[i].end_s || x[i].label != y[i].label) return false;
  return true;
}

bool SameExactly(const Annotation& a, const Annotation& b) {
  if (a.start_s != b.start_s || a.end_s != b.end_s || a.tiers.size() != b.tiers.size()) return false;
  for (std::size_t t = 0; t < a.tiers.size(); ++t) {
    const auto &x = a.tiers[t], &y = b.tiers[t];
    if (x.name != y.name || x.kind != y.kind || x.start_s != y.start_s || x.end_s != y.end_s ||
        x.points.size() != y.points.size() || !SameIntervals(a, b, t, false))
      return false;
    for (std::size_t i = 0; i < x.points.size(); ++i)
      if (x.points[i].time_s != y.points[i].time_s || x.points[i].label != y.points[i].label) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const int format = data[0] % 3;
  Annotation annotation;
  try {
    switch (format) {
      case 0: annotation = facecap::io::ParseHtkLabel(text, "fuzz.lab"); break;
      case 1: annotation = facecap::io::ParseLabelJson(text, "fuzz.json"); break;
      default: annotation = facecap::io::ParseBasPartitur(text, "fuzz.par"); break;
    }
  } catch (const facecap::Error&) {
    return 0;
  }
  try {
    switch (format) {
      case 0: {
        const Annotation again = facecap::io::ParseHtkLabel(facecap::io::SerializeHtkLabel(annotation), "again.lab");
        if (!SameIntervals(annotation, again, 0, true)) std::abort();
        break;
      }
      case 1: {
        const Annotation again = facecap::io::ParseLabelJson(facecap::io::SerializeLabelJson(annotation), "again.json");
        if (!SameExactly(annotation, again)) std::abort();
        break;
      }
      default: {
        const double rate = 16000;  // the parsed rate is not kept; compare at a rate we choose
        const Annotation once = facecap::io::ParseBasPartitur(facecap::io::SerializeBasPartitur(annotation, rate), "a.par");
        const Annotation twice = facecap::io::ParseBasPartitur(facecap::io::SerializeBasPartitur(once, rate), "b.par");
        if (!SameIntervals(once, twice, 0, false)) std::abort();
        break;
      }
    }
  } catch (const facecap::Error&) {
    // Writers may refuse what cannot be held (e.g. times too large for the sample counter).
  }
  return 0;
}

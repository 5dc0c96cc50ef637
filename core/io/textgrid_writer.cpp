// The TextGrid writer: Praat 6.3's own long, short and chronological text layouts, byte for byte
// (checked against files Praat wrote), including its trailing spaces and number formatting.
#include <array>
#include <charconv>
#include <cmath>
#include <iterator>
#include <string>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid.h"
#include "core/io/textgrid_tiers.h"

namespace facecap::io {
namespace {

// Praat's Melder_double: %.15g, widened to %.16g and %.17g until the text reads back to the same
// double (checked against Praat 6.3: 1e15 prints "1e+15", 2^53 "9007199254740992", -0 "-0").
// to_chars with a precision is printf's %g without the locale.
std::string PraatDouble(double value) {
  std::array<char, 64> buffer{};
  for (int precision : {15, 16, 17}) {
    auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value, std::chars_format::general, precision);
    std::string text(buffer.data(), result.ptr);
    double back = 0;
    if (precision == 17 || (ParseDouble(text, back) && back == value)) return text;
  }
  return {};
}

// Praat's string syntax: in double quotes, with a quote inside written twice.
std::string Quoted(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 2);
  out.push_back('"');
  for (char c : text) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  out.push_back('"');
  return out;
}

const char* ClassName(const core::LabelTier& tier) {
  return tier.kind == core::TierKind::kInterval ? "IntervalTier" : "TextTier";
}

// fmt::format_to rather than operator+ chains: GCC 12 emits a false -Wrestrict on those.
template <typename... Args>
void Put(std::string& out, fmt::format_string<Args...> format, Args&&... args) {
  fmt::format_to(std::back_inserter(out), format, std::forward<Args>(args)...);
}

void WriteLong(const core::Annotation& grid, std::string& out) {
  out += "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n";
  Put(out, "xmin = {} \nxmax = {} \ntiers? <exists> \nsize = {} \nitem []: \n", PraatDouble(grid.start_s),
      PraatDouble(grid.end_s), grid.tiers.size());
  for (std::size_t t = 0; t < grid.tiers.size(); ++t) {
    const core::LabelTier& tier = grid.tiers[t];
    Put(out, "    item [{}]:\n        class = \"{}\" \n        name = {} \n", t + 1, ClassName(tier), Quoted(tier.name));
    Put(out, "        xmin = {} \n        xmax = {} \n", PraatDouble(tier.start_s), PraatDouble(tier.end_s));
    if (tier.kind == core::TierKind::kInterval) {
      Put(out, "        intervals: size = {} \n", tier.intervals.size());
      for (std::size_t i = 0; i < tier.intervals.size(); ++i) {
        const core::Interval& interval = tier.intervals[i];
        Put(out, "        intervals [{}]:\n            xmin = {} \n            xmax = {} \n            text = {} \n",
            i + 1, PraatDouble(interval.start_s), PraatDouble(interval.end_s), Quoted(interval.label));
      }
    } else {
      Put(out, "        points: size = {} \n", tier.points.size());
      for (std::size_t i = 0; i < tier.points.size(); ++i)
        Put(out, "        points [{}]:\n            number = {} \n            mark = {} \n", i + 1,
            PraatDouble(tier.points[i].time_s), Quoted(tier.points[i].label));
    }
  }
}

void WriteShort(const core::Annotation& grid, std::string& out) {
  out += "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n";
  Put(out, "{}\n{}\n<exists>\n{}\n", PraatDouble(grid.start_s), PraatDouble(grid.end_s), grid.tiers.size());
  for (const core::LabelTier& tier : grid.tiers) {
    Put(out, "\"{}\"\n{}\n{}\n{}\n{}\n", ClassName(tier), Quoted(tier.name), PraatDouble(tier.start_s),
        PraatDouble(tier.end_s), tier.size());
    for (const core::Interval& interval : tier.intervals)
      Put(out, "{}\n{}\n{}\n", PraatDouble(interval.start_s), PraatDouble(interval.end_s), Quoted(interval.label));
    for (const core::PointLabel& point : tier.points) Put(out, "{}\n{}\n", PraatDouble(point.time_s), Quoted(point.label));
  }
}

// Praat's comment line names the tier; a line break inside a name would end the comment early
// and turn the rest into tokens, so it is written as a space there (only there).
std::string CommentSafe(const std::string& name) {
  std::string safe = name;
  for (char& c : safe)
    if (c == '\n' || c == '\r') c = ' ';
  return safe;
}

void WriteChronological(const core::Annotation& grid, std::string& out) {
  out += "\"Praat chronological TextGrid text file\"\n";
  Put(out, "{} {}   ! Time domain.\n{}   ! Number of tiers.", PraatDouble(grid.start_s), PraatDouble(grid.end_s),
      grid.tiers.size());
  for (const core::LabelTier& tier : grid.tiers)
    Put(out, "\n\"{}\" {} {} {}", ClassName(tier), Quoted(tier.name), PraatDouble(tier.start_s), PraatDouble(tier.end_s));
  // Praat's order: by start time, then tier number, then element number; a k-way merge of the
  // (already sorted) tiers gives the same order without copying.
  std::vector<std::size_t> next(grid.tiers.size(), 0);
  const auto time_of = [&](std::size_t t) {
    const core::LabelTier& tier = grid.tiers[t];
    return tier.kind == core::TierKind::kInterval ? tier.intervals[next[t]].start_s : tier.points[next[t]].time_s;
  };
  while (true) {
    std::size_t best = grid.tiers.size();
    for (std::size_t t = 0; t < grid.tiers.size(); ++t) {
      if (next[t] >= grid.tiers[t].size()) continue;
      if (best == grid.tiers.size() || time_of(t) < time_of(best)) best = t;
    }
    if (best == grid.tiers.size()) break;
    const core::LabelTier& tier = grid.tiers[best];
    Put(out, "\n\n! {}:\n{} ", CommentSafe(tier.name), best + 1);
    if (tier.kind == core::TierKind::kInterval) {
      const core::Interval& interval = tier.intervals[next[best]];
      Put(out, "{} {}\n{}", PraatDouble(interval.start_s), PraatDouble(interval.end_s), Quoted(interval.label));
    } else {
      const core::PointLabel& point = tier.points[next[best]];
      Put(out, "{} \n{}", PraatDouble(point.time_s), Quoted(point.label));
    }
    ++next[best];
  }
}

}  // namespace

std::string SerializeTextGrid(const core::Annotation& annotation, TextGridStyle style) {
  const core::Annotation grid = labels::CoverTiers(annotation);
  std::string out;
  switch (style) {
    case TextGridStyle::kLong: WriteLong(grid, out); break;
    case TextGridStyle::kShort: WriteShort(grid, out); break;
    case TextGridStyle::kChronological: WriteChronological(grid, out); break;
  }
  // Praat's rule: ASCII stays ASCII (valid UTF-8); anything else goes out as UTF-16 BE with a BOM,
  // which every Praat version reads.
  for (char c : out)
    if (static_cast<unsigned char>(c) >= 0x80) return EncodeUtf16Be(out, true);
  return out;
}

void WriteTextGrid(const core::Annotation& annotation, const std::filesystem::path& path, TextGridStyle style) {
  WriteFileAtomically(path, SerializeTextGrid(annotation, style));
}

}  // namespace facecap::io

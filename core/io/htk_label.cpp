#include "core/io/htk_label.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid_tiers.h"

namespace facecap::io {
namespace {

constexpr double kUnitsPerSecond = 1e7;  // HTK times are in 100 ns units

bool IsSpace(char c) { return c == ' ' || c == '\t'; }

// HTK's ReadString: a field is a bare word, or a "..." / '...' string in which a backslash escapes
// the next character (or starts a three-digit octal code). False for an unterminated string.
bool NextField(std::string_view line, std::size_t& i, std::string& field) {
  field.clear();
  while (i < line.size() && IsSpace(line[i])) ++i;
  if (i >= line.size()) return false;
  const char quote = line[i];
  if (quote != '"' && quote != '\'') {
    while (i < line.size() && !IsSpace(line[i])) field.push_back(line[i++]);
    return true;
  }
  const std::size_t open = i;
  for (++i; i < line.size(); ++i) {
    char c = line[i];
    if (c == quote) {
      ++i;
      return true;
    }
    if (c == '\\' && i + 1 < line.size()) {
      c = line[++i];
      if (i + 2 < line.size() && c >= '0' && c <= '7' && line[i + 1] >= '0' && line[i + 1] <= '7' &&
          line[i + 2] >= '0' && line[i + 2] <= '7') {
        c = static_cast<char>(((c - '0') << 6) | ((line[i + 1] - '0') << 3) | (line[i + 2] - '0'));
        i += 2;
      }
    }
    field.push_back(c);
  }
  i = open;  // left at the opening quote so the caller can tell "unterminated" from "missing"
  return false;
}

bool ParseTime(const std::string& field, std::int64_t& units) { return ParseInt64(field, units) && units >= 0; }

// Quotes a label when HTK would otherwise split or misread it.
std::string QuoteLabel(const std::string& label) {
  bool plain = !label.empty() && label.front() != '"' && label.front() != '\'';
  for (char c : label)
    if (IsSpace(c) || c == '\\' || c == '\n' || c == '\r') plain = false;
  if (plain && label != "///" && label != ".") return label;
  std::string quoted = "\"";
  for (char c : label) {
    if (c == '"' || c == '\\') quoted.push_back('\\');
    if (c == '\n' || c == '\r') {  // a raw line break would end the record; HTK's octal escape keeps it
      quoted += c == '\n' ? "\\012" : "\\015";
      continue;
    }
    quoted.push_back(c);
  }
  return quoted + "\"";
}

const core::LabelTier& PickTier(const core::Annotation& annotation, const std::string& tier_name) {
  if (!tier_name.empty()) {
    const core::LabelTier* tier = annotation.FindTier(tier_name);
    if (!tier || tier->kind != core::TierKind::kInterval)
      throw Error("cannot write an HTK label file: there is no interval tier named \"" + tier_name + "\"");
    return *tier;
  }
  if (const core::LabelTier* phones = annotation.FindTier("phones"); phones && phones->kind == core::TierKind::kInterval)
    return *phones;
  for (const core::LabelTier& tier : annotation.tiers)
    if (tier.kind == core::TierKind::kInterval) return tier;
  throw Error("cannot write an HTK label file: the annotation has no interval tier");
}

}  // namespace

bool SniffHtkLabel(std::span<const std::uint8_t> head) {
  const std::string_view text = StripUtf8Bom(std::string_view(reinterpret_cast<const char*>(head.data()), head.size()));
  if (StartsWith(text, "#!MLF!#")) return true;
  LineReader reader(text);
  std::string_view line;
  while (reader.Next(line)) {
    line = Trim(line);
    if (line.empty() || line.front() == '#') continue;
    std::size_t i = 0;
    std::string start, end, label;
    std::int64_t a = 0, b = 0;
    return NextField(line, i, start) && NextField(line, i, end) && NextField(line, i, label) && ParseTime(start, a) &&
           ParseTime(end, b) && b >= a;
  }
  return false;
}

core::Annotation ParseHtkLabel(std::string_view bytes, const std::string& source_name, const std::string& tier_name) {
  const std::string text = DecodeText(bytes, source_name);
  LineReader reader(text);
  std::string_view line;
  core::LabelTier tier;
  tier.name = tier_name;
  std::string start, end, label;
  bool in_mlf = false;
  while (reader.Next(line)) {
    line = Trim(line);
    const std::uint64_t number = reader.line_number();
    if (line.empty()) continue;
    if (line.front() == '#') {  // "#!MLF!#" opens a master label file; HTK has no other '#' lines
      in_mlf = in_mlf || StartsWith(line, "#!MLF!#");
      continue;
    }
    if (in_mlf && line.front() == '"' && tier.intervals.empty()) continue;  // the first file's "*/name.lab"
    if (line == "///" || (in_mlf && line == ".")) break;  // keep the first transcription only
    std::size_t i = 0;
    if (!NextField(line, i, start) || !NextField(line, i, end))
      throw FormatError::AtLine(source_name, number, "a label line \"start end label [score]\" (times in 100 ns units)");
    std::int64_t start_units = 0, end_units = 0;
    if (!ParseTime(start, start_units) || !ParseTime(end, end_units))
      throw FormatError::AtLine(source_name, number,
                                fmt::format("start and end times as whole numbers >= 0 of 100 ns, found \"{}\" \"{}\"",
                                            start.substr(0, 30), end.substr(0, 30)));
    if (!NextField(line, i, label))
      throw FormatError::AtLine(source_name, number, i < line.size() ? "a closing quote for the quoted label"
                                                                     : "a label after the start and end times");
    // Octal escapes can spell bytes that are not UTF-8 (HTK predates it): read those as Latin-1
    // so every label stays valid UTF-8.
    if (!IsValidUtf8(label)) label = Latin1ToUtf8(label);
    // What follows is an optional score and auxiliary levels ("name [score] {auxname [auxscore]}");
    // the first level is the tier, so the rest is not needed (nor checked: a word there is an
    // auxiliary name, not a bad score).
    core::Interval interval{static_cast<double>(start_units) / kUnitsPerSecond,
                            static_cast<double>(end_units) / kUnitsPerSecond, label};
    if (std::string problem = labels::AppendInterval(tier, std::move(interval)); !problem.empty())
      throw FormatError::AtLine(source_name, number, "the label " + problem);
  }
  core::Annotation annotation;
  // HTK times count from the start of the audio, so the domain starts at 0.
  tier.end_s = tier.intervals.empty() ? 0.0 : tier.intervals.back().end_s;
  annotation.tiers.push_back(std::move(tier));
  labels::FitDomains(annotation);
  return annotation;
}

core::Annotation ReadHtkLabel(const std::filesystem::path& path, const std::string& tier_name) {
  return ParseHtkLabel(ReadFileBytes(path), path.string(), tier_name);
}

std::string SerializeHtkLabel(const core::Annotation& annotation, const std::string& tier_name) {
  labels::CheckWritable(annotation);
  const core::LabelTier& tier = PickTier(annotation, tier_name);
  std::string out;
  for (const core::Interval& interval : tier.intervals) {
    if (interval.label.empty()) continue;
    const auto units = [](double seconds) {
      const double value = std::round(seconds * kUnitsPerSecond);
      if (!(value >= 0 && value < 9.2e18)) throw Error("cannot write a negative or huge time in an HTK label file");
      return static_cast<std::int64_t>(value);
    };
    out += fmt::format("{} {} {}\n", units(interval.start_s), units(interval.end_s), QuoteLabel(interval.label));
  }
  return out;
}

void WriteHtkLabel(const core::Annotation& annotation, const std::filesystem::path& path, const std::string& tier_name) {
  WriteFileAtomically(path, SerializeHtkLabel(annotation, tier_name));
}

}  // namespace facecap::io

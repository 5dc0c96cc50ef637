#include "core/io/bas_partitur.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid_tiers.h"

namespace facecap::io {
namespace {

constexpr std::string_view kPause = "<p:>";  // MAU's silence symbol (word index -1)

// "KEY: rest" with a key of 2–4 upper-case letters or digits, as the BAS tier names are.
bool SplitKey(std::string_view line, std::string_view& key, std::string_view& rest) {
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos || colon < 2 || colon > 4) return false;
  for (std::size_t k = 0; k < colon; ++k)
    if (!((line[k] >= 'A' && line[k] <= 'Z') || (line[k] >= '0' && line[k] <= '9'))) return false;
  key = line.substr(0, colon);
  rest = Trim(line.substr(colon + 1));
  return true;
}

// The first field and what follows it (trimmed), for "ORT: 3 word with spaces".
std::string_view TakeField(std::string_view& rest) {
  rest = Trim(rest);
  std::size_t end = 0;
  while (end < rest.size() && rest[end] != ' ' && rest[end] != '\t') ++end;
  const std::string_view field = rest.substr(0, end);
  rest = Trim(rest.substr(end));
  return field;
}

// Word links may list several words ("2,3"); the first decides which word a segment belongs to.
bool ParseWordIndex(std::string_view field, std::int64_t& index) {
  const std::size_t comma = field.find_first_of(",;");
  return ParseInt64(field.substr(0, comma), index) && index >= -1;
}

struct MauSegment {
  std::int64_t begin = 0, duration = 0, word = -1;
  std::string phone;
  std::uint64_t line = 0;
};

std::int64_t ToSample(double seconds, double rate) {
  const double value = std::round(seconds * rate);
  if (!(value >= 0 && value < 9e15)) throw Error("cannot write a negative or huge time in a BAS Partitur file");
  return static_cast<std::int64_t>(value);
}

}  // namespace

bool SniffBasPartitur(std::span<const std::uint8_t> head) {
  const std::string_view text = StripUtf8Bom(std::string_view(reinterpret_cast<const char*>(head.data()), head.size()));
  LineReader reader(text);
  std::string_view line, key, rest;
  int keyed = 0;
  bool bas_key = false;
  while (reader.Next(line) && reader.line_number() <= 64) {
    line = Trim(line);
    if (line.empty()) continue;
    if (!SplitKey(line, key, rest)) return false;
    ++keyed;
    bas_key = bas_key || key == "LHD" || key == "SAM" || key == "MAU" || key == "ORT" || key == "LBD";
  }
  return keyed > 0 && bas_key;
}

core::Annotation ParseBasPartitur(std::string_view bytes, const std::string& source_name) {
  const std::string text = DecodeText(bytes, source_name);
  LineReader reader(text);
  std::string_view line, key, rest;
  double rate = 0;
  std::uint64_t rate_line = 0;
  std::map<std::int64_t, std::string> words;  // ORT: index → word
  std::vector<MauSegment> segments;
  while (reader.Next(line)) {
    line = Trim(line);
    const std::uint64_t number = reader.line_number();
    if (line.empty()) continue;
    if (!SplitKey(line, key, rest))
      throw FormatError::AtLine(source_name, number, "a \"KEY: value\" line (e.g. \"MAU: 0 799 -1 <p:>\")");
    if (key == "SAM") {
      if (!ParseDouble(rest, rate) || !std::isfinite(rate) || rate <= 0)
        throw FormatError::AtLine(source_name, number, "a positive sample rate after SAM:, found \"" +
                                                           std::string(rest.substr(0, 30)) + "\"");
      rate_line = number;
    } else if (key == "ORT") {
      std::int64_t index = 0;
      const std::string_view field = TakeField(rest);
      if (!ParseInt64(field, index) || index < 0)
        throw FormatError::AtLine(source_name, number, "\"ORT: <word number> <word>\", found \"" +
                                                           std::string(line.substr(0, 40)) + "\"");
      words[index] = std::string(rest);
    } else if (key == "MAU") {
      MauSegment segment;
      segment.line = number;
      const std::string_view begin = TakeField(rest), duration = TakeField(rest), word = TakeField(rest);
      if (!ParseInt64(begin, segment.begin) || !ParseInt64(duration, segment.duration) ||
          !ParseWordIndex(word, segment.word) || segment.begin < 0 || segment.duration < 0 || rest.empty() ||
          segment.begin > (std::int64_t{1} << 52) || segment.duration > (std::int64_t{1} << 52))
        throw FormatError::AtLine(source_name, number,
                                  "\"MAU: <begin sample> <duration samples> <word number or -1> <phone>\", found \"" +
                                      std::string(line.substr(0, 60)) + "\"");
      segment.phone = std::string(rest);
      segments.push_back(std::move(segment));
    }
    // LHD, REP, KAN, TRN, ... carry nothing the phones and words tiers need.
  }
  if (rate_line == 0) throw FormatError::AtLine(source_name, 1, "a \"SAM: <sample rate>\" line (none found)");
  core::Annotation annotation;
  core::LabelTier phones{"phones", core::TierKind::kInterval, 0.0, 0.0, {}, {}};
  std::map<std::int64_t, std::pair<double, double>> word_spans;
  for (const MauSegment& segment : segments) {
    // Inclusive duration: samples begin … begin+duration belong to the segment.
    const double start = static_cast<double>(segment.begin) / rate;
    const double end = static_cast<double>(segment.begin + segment.duration + 1) / rate;
    std::string label = segment.word < 0 && segment.phone == kPause ? std::string() : segment.phone;
    if (std::string problem = labels::AppendInterval(phones, {start, end, std::move(label)}); !problem.empty())
      throw FormatError::AtLine(source_name, segment.line, "the MAU segment " + problem);
    if (segment.word < 0) continue;
    if (!words.empty() && !words.contains(segment.word))
      throw FormatError::AtLine(source_name, segment.line,
                                fmt::format("a word number that has an ORT line, found {}", segment.word));
    auto [span, inserted] = word_spans.try_emplace(segment.word, start, end);
    if (!inserted) span->second = {std::min(span->second.first, start), std::max(span->second.second, end)};
  }
  phones.end_s = phones.intervals.empty() ? 0.0 : phones.intervals.back().end_s;
  annotation.tiers.push_back(std::move(phones));
  if (!words.empty()) {
    core::LabelTier word_tier{"words", core::TierKind::kInterval, 0.0, annotation.tiers[0].end_s, {}, {}};
    // Words without segments have no time and are left out.
    std::vector<core::Interval> spans;
    for (const auto& [index, span] : word_spans) spans.push_back({span.first, span.second, words[index]});
    std::sort(spans.begin(), spans.end(), [](const auto& a, const auto& b) { return a.start_s < b.start_s; });
    for (core::Interval& interval : spans)
      if (std::string problem = labels::AppendInterval(word_tier, std::move(interval)); !problem.empty())
        throw FormatError::AtLine(source_name, 1, "the words' MAU segments interleave: a word " + problem);
    annotation.tiers.push_back(std::move(word_tier));
  }
  labels::FitDomains(annotation);
  return annotation;
}

core::Annotation ReadBasPartitur(const std::filesystem::path& path) {
  return ParseBasPartitur(ReadFileBytes(path), path.string());
}

std::string SerializeBasPartitur(const core::Annotation& annotation, double sample_rate_hz) {
  if (!std::isfinite(sample_rate_hz) || sample_rate_hz <= 0)
    throw Error("the BAS Partitur sample rate must be a positive number of Hz");
  labels::CheckWritable(annotation);
  const core::LabelTier* phones = annotation.FindTier("phones");
  if (!phones || phones->kind != core::TierKind::kInterval) {
    phones = nullptr;
    for (const core::LabelTier& tier : annotation.tiers)
      if (tier.kind == core::TierKind::kInterval && tier.name != "words") {
        phones = &tier;
        break;
      }
  }
  if (!phones) throw Error("cannot write a BAS Partitur file: the annotation has no phones (interval) tier");
  for (const core::Interval& interval : phones->intervals)
    if (interval.label.find_first_of("\r\n") != std::string::npos)
      throw Error("cannot write a BAS Partitur file: the phone label \"" + interval.label + "\" has a line break");
  std::string out = "LHD: Partitur 1.3\n";
  out += "SAM: " + FormatDouble(sample_rate_hz) + "\n";
  out += "LBD:\n";
  // ORT numbers the labelled words from 0; a phone belongs to the word that holds its midpoint.
  std::vector<const core::Interval*> words;
  if (const core::LabelTier* word_tier = annotation.FindTier("words"); word_tier && word_tier != phones) {
    for (const core::Interval& word : word_tier->intervals) {
      if (word.label.empty()) continue;
      if (word.label.find_first_of("\r\n") != std::string::npos)
        throw Error("cannot write a BAS Partitur file: the word \"" + word.label + "\" has a line break");
      out += fmt::format("ORT: {} {}\n", words.size(), word.label);
      words.push_back(&word);
    }
  }
  std::size_t word = 0;
  for (const core::Interval& interval : phones->intervals) {
    const std::int64_t begin = ToSample(interval.start_s, sample_rate_hz);
    const std::int64_t end = ToSample(interval.end_s, sample_rate_hz);
    if (end <= begin) continue;  // shorter than a sample: MAU cannot hold it
    const double middle = 0.5 * (interval.start_s + interval.end_s);
    while (word < words.size() && words[word]->end_s <= middle) ++word;
    const bool in_word = !interval.label.empty() && word < words.size() && words[word]->start_s <= middle;
    out += fmt::format("MAU: {} {} {} {}\n", begin, end - begin - 1, in_word ? static_cast<std::int64_t>(word) : -1,
                       interval.label.empty() ? std::string(kPause) : interval.label);
  }
  return out;
}

void WriteBasPartitur(const core::Annotation& annotation, const std::filesystem::path& path, double sample_rate_hz) {
  WriteFileAtomically(path, SerializeBasPartitur(annotation, sample_rate_hz));
}

}  // namespace facecap::io

#include "core/io/textgrid.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid_tiers.h"
#include "core/io/textgrid_tokenizer.h"

namespace facecap::io {
namespace {

constexpr std::string_view kChronologicalHeader = "Praat chronological TextGrid text file";

// What is being read, for messages such as `expected a number for the xmax of interval 3 of
// tier "phones"`. Built only when something goes wrong.
struct Field {
  const char* what;                    // "xmax"
  const char* entry_kind = nullptr;    // "interval" / "point"
  std::size_t entry = 0;               // 0-based
  const core::LabelTier* tier = nullptr;
  std::size_t tier_index = 0;

  std::string Describe() const {
    std::string text = fmt::format("the {}", what);
    if (entry_kind) text += fmt::format(" of {} {}", entry_kind, entry + 1);
    if (tier) text += fmt::format(" of tier {} (\"{}\")", tier_index + 1, tier->name);
    else if (!entry_kind && tier_index > 0) text += fmt::format(" of tier {}", tier_index);
    return text;
  }
};

// The tokens with one of lookahead, read from the text as the parser asks for them.
class TokenStream {
 public:
  TokenStream(std::string_view text, const std::string& source, std::uint64_t last_line)
      : tokenizer_(text, source), source_(source), last_line_(last_line) {
    Advance();
  }

  bool AtEnd() const { return !have_; }
  // At most this many tokens are left (each takes two bytes but the last).
  std::size_t Remaining() const { return have_ ? 1 + tokenizer_.RemainingBytes() / 2 : 0; }
  const std::string& source() const { return source_; }

  [[noreturn]] void Fail(std::uint64_t line, const std::string& message) const {
    throw FormatError::AtLine(source_, line, message);
  }
  std::uint64_t Line() const { return AtEnd() ? last_line_ : next_.line; }

  // The next token, which must be of `kind`; moved out (valid until the next call).
  PraatToken& Take(PraatToken::Kind kind, const Field& field) {
    if (AtEnd())
      Fail(last_line_, fmt::format("expected {} for {}, found the end of the file (truncated?)", ToString(kind),
                                   field.Describe()));
    if (next_.kind != kind) {
      std::string found = ToString(next_.kind);
      if (next_.kind == PraatToken::Kind::kString) found = fmt::format("the string \"{}\"", next_.text.substr(0, 40));
      if (next_.kind == PraatToken::Kind::kFlag) found = "<" + next_.text + ">";
      if (next_.kind == PraatToken::Kind::kNumber) found = "the number " + FormatDouble(next_.number);
      Fail(next_.line, fmt::format("expected {} for {}, found {}", ToString(kind), field.Describe(), found));
    }
    std::swap(taken_, next_);
    Advance();
    return taken_;
  }

  double Time(const Field& field) {
    const PraatToken& token = Take(PraatToken::Kind::kNumber, field);
    if (!std::isfinite(token.number))
      Fail(token.line, fmt::format("expected a finite number for {}, found {}", field.Describe(),
                                   std::isnan(token.number) ? "an undefined value" : "an infinite value"));
    return token.number;
  }

  std::string String(const Field& field) { return std::move(Take(PraatToken::Kind::kString, field).text); }

  // Counts must be whole and non-negative; `limit` bounds them so a corrupt count cannot make a
  // loop run (or a vector reserve) far beyond what the file could hold.
  std::size_t Count(const Field& field) {
    const PraatToken& token = Take(PraatToken::Kind::kNumber, field);
    if (!(token.number >= 0) || token.number != std::floor(token.number) || token.number > 1e12)
      Fail(token.line, fmt::format("expected a whole number >= 0 for {}, found {}", field.Describe(),
                                   FormatDouble(token.number)));
    return static_cast<std::size_t>(token.number);
  }

 private:
  void Advance() { have_ = tokenizer_.Next(next_); }

  PraatTokenizer tokenizer_;
  const std::string& source_;
  std::uint64_t last_line_;
  PraatToken next_, taken_;
  bool have_ = false;
};

void CheckDomain(TokenStream& in, std::uint64_t line, double xmin, double xmax, const std::string& whose) {
  if (xmax < xmin)
    in.Fail(line, fmt::format("{} ends at {}, before it starts at {}", whose, FormatDouble(xmax), FormatDouble(xmin)));
}

core::TierKind ReadTierClass(TokenStream& in, std::size_t tier_index) {
  const std::uint64_t line = in.Line();
  const std::string tier_class = in.String(Field{"class", nullptr, 0, nullptr, tier_index + 1});
  if (tier_class == "IntervalTier") return core::TierKind::kInterval;
  if (tier_class == "TextTier") return core::TierKind::kPoint;
  in.Fail(line, fmt::format("expected the class \"IntervalTier\" or \"TextTier\" for tier {}, found \"{}\"",
                            tier_index + 1, tier_class.substr(0, 40)));
}

void ReadTierHeader(TokenStream& in, core::LabelTier& tier, std::size_t tier_index) {
  tier.name = in.String(Field{"name", nullptr, 0, nullptr, tier_index + 1});
  const std::uint64_t line = in.Line();
  tier.start_s = in.Time(Field{"xmin", nullptr, 0, &tier, tier_index});
  tier.end_s = in.Time(Field{"xmax", nullptr, 0, &tier, tier_index});
  CheckDomain(in, line, tier.start_s, tier.end_s, labels::DescribeTier(tier_index, tier.name));
}

void ReadEntry(TokenStream& in, core::LabelTier& tier, std::size_t tier_index, std::size_t entry) {
  const std::uint64_t line = in.Line();
  std::string problem;
  if (tier.kind == core::TierKind::kInterval) {
    core::Interval interval;
    interval.start_s = in.Time(Field{"xmin", "interval", entry, &tier, tier_index});
    interval.end_s = in.Time(Field{"xmax", "interval", entry, &tier, tier_index});
    interval.label = in.String(Field{"text", "interval", entry, &tier, tier_index});
    problem = labels::AppendInterval(tier, std::move(interval));
    if (!problem.empty())
      in.Fail(line, fmt::format("interval {} of {} {}", entry + 1, labels::DescribeTier(tier_index, tier.name), problem));
  } else {
    core::PointLabel point;
    point.time_s = in.Time(Field{"number (time)", "point", entry, &tier, tier_index});
    point.label = in.String(Field{"mark", "point", entry, &tier, tier_index});
    problem = labels::AppendPoint(tier, std::move(point));
    if (!problem.empty())
      in.Fail(line, fmt::format("point {} of {} {}", entry + 1, labels::DescribeTier(tier_index, tier.name), problem));
  }
}

// The long and the short text formats carry the same tokens in the same order.
void ReadOoText(TokenStream& in, core::Annotation& grid) {
  const std::uint64_t class_line = in.Line();
  const std::string object_class = in.String(Field{"object class"});
  if (object_class != "TextGrid")
    in.Fail(class_line, fmt::format("expected the object class \"TextGrid\", found \"{}\" (a different Praat "
                                    "object; save a TextGrid instead)", object_class.substr(0, 40)));
  const std::uint64_t line = in.Line();
  grid.start_s = in.Time(Field{"xmin of the TextGrid"});
  grid.end_s = in.Time(Field{"xmax of the TextGrid"});
  CheckDomain(in, line, grid.start_s, grid.end_s, "the TextGrid");
  const PraatToken& exists = in.Take(PraatToken::Kind::kFlag, Field{"tiers? flag (<exists> or <absent>)"});
  if (exists.text == "absent") return;
  if (exists.text != "exists")
    in.Fail(exists.line, fmt::format("expected <exists> or <absent> for the tiers, found <{}>", exists.text));
  const std::size_t tier_count = in.Count(Field{"number of tiers (size)"});
  // Every tier takes at least 5 tokens, so the file bounds what is worth reserving.
  grid.tiers.reserve(std::min(tier_count, in.Remaining() / 5));
  for (std::size_t t = 0; t < tier_count; ++t) {
    core::LabelTier& tier = grid.tiers.emplace_back();
    tier.kind = ReadTierClass(in, t);
    ReadTierHeader(in, tier, t);
    const bool intervals = tier.kind == core::TierKind::kInterval;
    const std::size_t count = in.Count(Field{intervals ? "number of intervals" : "number of points", nullptr, 0, &tier, t});
    const std::size_t per_entry = intervals ? 3 : 2;
    if (intervals) tier.intervals.reserve(std::min(count, in.Remaining() / per_entry));
    else tier.points.reserve(std::min(count, in.Remaining() / per_entry));
    for (std::size_t e = 0; e < count; ++e) ReadEntry(in, tier, t, e);
  }
  // Praat ignores what follows the last tier; so do we (some tools append notes).
}

void ReadChronological(TokenStream& in, core::Annotation& grid) {
  const std::uint64_t line = in.Line();
  grid.start_s = in.Time(Field{"xmin of the TextGrid"});
  grid.end_s = in.Time(Field{"xmax of the TextGrid"});
  CheckDomain(in, line, grid.start_s, grid.end_s, "the TextGrid");
  const std::size_t tier_count = in.Count(Field{"number of tiers"});
  grid.tiers.reserve(std::min(tier_count, in.Remaining() / 4));
  for (std::size_t t = 0; t < tier_count; ++t) {
    core::LabelTier& tier = grid.tiers.emplace_back();
    tier.kind = ReadTierClass(in, t);
    ReadTierHeader(in, tier, t);
  }
  // Entries run to the end of the file, sorted by time, each led by its 1-based tier number.
  std::vector<std::size_t> counts(grid.tiers.size(), 0);
  while (!in.AtEnd()) {
    const std::uint64_t entry_line = in.Line();
    const std::size_t number = in.Count(Field{"tier number of an entry"});
    if (number < 1 || number > grid.tiers.size())
      in.Fail(entry_line, fmt::format("expected a tier number from 1 to {} to start an entry, found {}",
                                      grid.tiers.size(), number));
    ReadEntry(in, grid.tiers[number - 1], number - 1, counts[number - 1]++);
  }
}

}  // namespace

bool SniffTextGrid(std::span<const std::uint8_t> head) {
  // UTF-16 heads are narrowed by dropping NUL bytes: enough to spot the ASCII header words.
  std::string ascii;
  ascii.reserve(head.size());
  for (std::uint8_t byte : head)
    if (byte != 0) ascii.push_back(static_cast<char>(byte));
  const std::string_view text(ascii);
  if (text.find(kChronologicalHeader) != std::string_view::npos) return true;
  const std::size_t file_type = text.find("ooTextFile");
  return file_type != std::string_view::npos && text.find("\"TextGrid\"", file_type) != std::string_view::npos;
}

core::Annotation ParseTextGrid(std::string_view bytes, const std::string& source_name) {
  const std::string text = NormalizeNewlines(DecodeText(bytes, source_name));
  std::uint64_t last_line = 1 + static_cast<std::uint64_t>(std::count(text.begin(), text.end(), '\n'));
  if (!text.empty() && text.back() == '\n') --last_line;
  TokenStream in(text, source_name, last_line);
  if (in.AtEnd()) in.Fail(1, "a Praat TextGrid, found no values at all (empty file?)");
  const std::uint64_t line = in.Line();
  const std::string file_type = in.String(Field{"file type (\"ooTextFile\")"});
  core::Annotation grid;
  if (file_type == kChronologicalHeader) {
    ReadChronological(in, grid);
  } else if (file_type == "ooTextFile" || file_type == "ooTextFile short") {
    ReadOoText(in, grid);
  } else {
    in.Fail(line, fmt::format("expected the file type \"ooTextFile\" or \"{}\", found \"{}\"{}", kChronologicalHeader,
                              file_type.substr(0, 40),
                              file_type == "ooBinaryFile" ? " (a binary TextGrid: save it as a text file in Praat)" : ""));
  }
  labels::FitDomains(grid);
  return grid;
}

core::Annotation ReadTextGrid(const std::filesystem::path& path) {
  return ParseTextGrid(ReadFileBytes(path), path.string());
}

}  // namespace facecap::io

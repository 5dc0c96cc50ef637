// TakeLabels' planned edits beyond moving a boundary and relabelling an interval, and writing a
// label file in the form it came in.
#include <algorithm>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "core/io/text_encoding.h"
#include "core/io/textgrid.h"
#include "viewer/label_document.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

constexpr double kMinimumGap = 0.001;  // s: no interval or point spacing the studio makes is shorter

LabelEdit Edit(LabelEdit::Kind kind, const std::string& tier, int index) {
  LabelEdit edit;
  edit.kind = kind;
  edit.tier = tier;
  edit.index = index;
  return edit;
}

}  // namespace

LabelEdit TakeLabels::PlanAddBoundary(const std::string& tier_name, double t_s) const {
  const core::LabelTier& tier = FileTier(tier_name);
  const double t = ToFile(t_s);
  for (int i = 0; i < static_cast<int>(tier.intervals.size()); ++i) {
    const core::Interval& interval = tier.intervals[i];
    if (t < interval.start_s || t >= interval.end_s) continue;
    if (t - interval.start_s < kMinimumGap || interval.end_s - t < kMinimumGap)
      throw Error(fmt::format("tier \"{}\" already has a boundary within 1 ms of {} s (interval {})", tier_name,
                              io::FormatDouble(t_s), i));
    LabelEdit edit = Edit(LabelEdit::Kind::kAddBoundary, tier_name, i);
    edit.new_s = t;
    edit.old_label = interval.label;
    return edit;
  }
  throw Error(fmt::format("{} s is outside tier \"{}\"", io::FormatDouble(t_s), tier_name));
}

LabelEdit TakeLabels::PlanRemoveBoundary(const std::string& tier_name, int index) const {
  const core::LabelTier& tier = FileTier(tier_name);
  if (index < 0 || index + 1 >= static_cast<int>(tier.intervals.size()))
    throw Error(fmt::format("tier \"{}\" has no boundary after interval {}", tier_name, index));
  LabelEdit edit = Edit(LabelEdit::Kind::kRemoveBoundary, tier_name, index);
  edit.old_s = tier.intervals[index].end_s;
  edit.old_label = tier.intervals[index].label;
  edit.right_label = tier.intervals[index + 1].label;
  edit.new_label = edit.old_label + edit.right_label;
  return edit;
}

LabelEdit TakeLabels::PlanInsertTier(int position, const std::string& name, core::TierKind kind) const {
  if (name.empty()) throw Error("a new tier needs a name");
  if (annotation_.FindTier(name)) throw Error(fmt::format("{} already has a tier \"{}\"", source_.path.string(), name));
  if (position < 0 || position > static_cast<int>(annotation_.tiers.size()))
    throw Error(fmt::format("{} has {} tiers: no place {} for a new one", source_.path.string(), annotation_.tiers.size(), position + 1));
  core::LabelTier tier;
  tier.name = name;
  tier.kind = kind;
  tier.start_s = annotation_.start_s;
  tier.end_s = annotation_.end_s;
  if (kind == core::TierKind::kInterval) tier.intervals.push_back({tier.start_s, tier.end_s, ""});
  LabelEdit edit = Edit(LabelEdit::Kind::kInsertTier, name, position);
  edit.tier_content = std::move(tier);
  return edit;
}

LabelEdit TakeLabels::PlanRemoveTier(const std::string& name) const {
  for (int k = 0; k < static_cast<int>(annotation_.tiers.size()); ++k)
    if (annotation_.tiers[k].name == name) {
      LabelEdit edit = Edit(LabelEdit::Kind::kRemoveTier, name, k);
      edit.tier_content = annotation_.tiers[k];
      return edit;
    }
  throw Error(fmt::format("{} has no tier \"{}\"", source_.path.string(), name));
}

LabelEdit TakeLabels::PlanRenameTier(const std::string& name, const std::string& new_name) const {
  if (!annotation_.FindTier(name)) throw Error(fmt::format("{} has no tier \"{}\"", source_.path.string(), name));
  if (new_name.empty()) throw Error(fmt::format("tier \"{}\" needs a name", name));
  if (annotation_.FindTier(new_name)) throw Error(fmt::format("{} already has a tier \"{}\"", source_.path.string(), new_name));
  LabelEdit edit = Edit(LabelEdit::Kind::kRenameTier, name, 0);
  edit.new_name = new_name;
  return edit;
}

LabelEdit TakeLabels::PlanAddPoint(const std::string& tier_name, double t_s, const std::string& label) const {
  const core::LabelTier& tier = FileTier(tier_name, core::TierKind::kPoint);
  const double t = ToFile(t_s);
  if (t < tier.start_s || t > tier.end_s) throw Error(fmt::format("{} s is outside tier \"{}\"", io::FormatDouble(t_s), tier_name));
  const auto next = std::lower_bound(tier.points.begin(), tier.points.end(), t,
                                     [](const core::PointLabel& point, double time) { return point.time_s < time; });
  const int index = static_cast<int>(next - tier.points.begin());
  if ((next != tier.points.end() && next->time_s - t < kMinimumGap) || (index > 0 && t - tier.points[index - 1].time_s < kMinimumGap))
    throw Error(fmt::format("tier \"{}\" already has a point within 1 ms of {} s", tier_name, io::FormatDouble(t_s)));
  LabelEdit edit = Edit(LabelEdit::Kind::kAddPoint, tier_name, index);
  edit.new_s = t;
  edit.new_label = label;
  return edit;
}

LabelEdit TakeLabels::PlanRemovePoint(const std::string& tier_name, int index) const {
  const core::LabelTier& tier = FileTier(tier_name, core::TierKind::kPoint);
  if (index < 0 || index >= static_cast<int>(tier.points.size()))
    throw Error(fmt::format("point tier \"{}\" has no point {}", tier_name, index));
  LabelEdit edit = Edit(LabelEdit::Kind::kRemovePoint, tier_name, index);
  edit.old_s = tier.points[index].time_s;
  edit.old_label = tier.points[index].label;
  return edit;
}

LabelEdit TakeLabels::PlanMovePoint(const std::string& tier_name, int index, double t_s) const {
  const core::LabelTier& tier = FileTier(tier_name, core::TierKind::kPoint);
  const int n = static_cast<int>(tier.points.size());
  if (index < 0 || index >= n) throw Error(fmt::format("point tier \"{}\" has no point {}", tier_name, index));
  const double lo = index > 0 ? tier.points[index - 1].time_s + kMinimumGap : tier.start_s;
  const double hi = index + 1 < n ? tier.points[index + 1].time_s - kMinimumGap : tier.end_s;
  LabelEdit edit = Edit(LabelEdit::Kind::kMovePoint, tier_name, index);
  edit.old_s = tier.points[index].time_s;
  edit.new_s = std::clamp(ToFile(t_s), lo, std::max(lo, hi));
  return edit;
}

LabelEdit TakeLabels::PlanPointLabel(const std::string& tier_name, int index, const std::string& label) const {
  const core::LabelTier& tier = FileTier(tier_name, core::TierKind::kPoint);
  if (index < 0 || index >= static_cast<int>(tier.points.size()))
    throw Error(fmt::format("point tier \"{}\" has no point {}", tier_name, index));
  LabelEdit edit = Edit(LabelEdit::Kind::kPointLabel, tier_name, index);
  edit.old_label = tier.points[index].label;
  edit.new_label = label;
  return edit;
}

namespace {

io::TextGridStyle SniffStyle(const std::string& text) {
  if (text.find("Praat chronological TextGrid text file") < 80) return io::TextGridStyle::kChronological;
  // The long form names its fields: its first field after the two header lines is "xmin = …";
  // the short form has the bare number there.
  std::size_t at = 0;
  for (int line = 0; line < 2 && at != std::string::npos; ++line) at = text.find('\n', at + (line > 0));
  if (at == std::string::npos) return io::TextGridStyle::kLong;
  at = text.find_first_not_of(" \t\r\n", at);
  return at != std::string::npos && text.compare(at, 4, "xmin") == 0 ? io::TextGridStyle::kLong : io::TextGridStyle::kShort;
}

// UTF-8 → ISO 8859-1; false when a character does not fit (code point ≥ 256).
bool ToLatin1(const std::string& utf8, std::string& out) {
  out.clear();
  for (std::size_t i = 0; i < utf8.size(); ++i) {
    const auto b = static_cast<unsigned char>(utf8[i]);
    if (b < 0x80) {
      out += static_cast<char>(b);
    } else if ((b == 0xC2 || b == 0xC3) && i + 1 < utf8.size()) {
      out += static_cast<char>(((b & 0x1F) << 6) | (static_cast<unsigned char>(utf8[++i]) & 0x3F));
    } else {
      return false;
    }
  }
  return true;
}

}  // namespace

void WriteLabelFile(const core::Annotation& annotation, const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
  if (extension != ".textgrid" || !fs::exists(path)) return io::WriteAnnotation(annotation, path);
  const std::string bytes = io::ReadFileBytes(path);
  io::TextEncoding encoding = io::TextEncoding::kUtf8;
  const std::string text = io::DecodeText(bytes, path.string(), &encoding);
  const bool bom = bytes.size() >= 2 && ((bytes[0] == '\xFE' && bytes[1] == '\xFF') || (bytes[0] == '\xFF' && bytes[1] == '\xFE'));
  std::string out = io::SerializeTextGrid(annotation, SniffStyle(text));
  if (out.size() >= 2 && out[0] == '\xFE' && out[1] == '\xFF') out = io::DecodeText(out, path.string());  // back to UTF-8
  if (text.find("\r\n") != std::string::npos) {
    std::string crlf;
    crlf.reserve(out.size() + out.size() / 16);
    for (char c : out) c == '\n' ? crlf += "\r\n" : crlf += c;
    out = std::move(crlf);
  }
  std::string encoded;
  switch (encoding) {
    case io::TextEncoding::kUtf8: encoded = std::move(out); break;
    case io::TextEncoding::kUtf8WithBom: encoded = "\xEF\xBB\xBF" + out; break;
    case io::TextEncoding::kUtf16Le: encoded = io::EncodeUtf16Le(out, bom); break;
    case io::TextEncoding::kUtf16Be: encoded = io::EncodeUtf16Be(out, bom); break;
    case io::TextEncoding::kLatin1:
      if (!ToLatin1(out, encoded)) encoded = io::EncodeUtf16Be(out, true);  // Praat's choice for what Latin-1 cannot hold
      break;
  }
  io::WriteFileAtomically(path, encoded);
}

}  // namespace facecap::viewer

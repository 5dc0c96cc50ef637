#include "core/io/label_json.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/textgrid_tiers.h"

namespace facecap::io {
namespace {

// ordered_json keeps the tiers of MFA's object layout in file order (plain json sorts keys).
using Json = nlohmann::ordered_json;

class Reader {
 public:
  explicit Reader(const std::string& source) : source_(source) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& message) const {
    throw FormatError(source_, {}, path + ": " + message);
  }

  double Number(const Json& parent, const std::string& path, const char* key) const {
    const auto found = parent.find(key);
    if (found == parent.end()) Fail(path, fmt::format("missing the number \"{}\"", key));
    return Number(*found, path + "." + key);
  }
  double Number(const Json& value, const std::string& path) const {
    if (!value.is_number()) Fail(path, fmt::format("expected a number, found {}", value.type_name()));
    const double number = value.get<double>();
    if (!std::isfinite(number)) Fail(path, "expected a finite number (1e400 and the like overflow a double)");
    return number;
  }
  std::string String(const Json& value, const std::string& path) const {
    if (!value.is_string()) Fail(path, fmt::format("expected a string, found {}", value.type_name()));
    return value.get<std::string>();
  }

  // entries: [[start, end, label], …] or [[time, label], …].
  void Entries(const Json& entries, const std::string& path, core::LabelTier& tier) const {
    if (!entries.is_array()) Fail(path, fmt::format("expected an array of entries, found {}", entries.type_name()));
    const bool intervals = tier.kind == core::TierKind::kInterval;
    if (intervals) tier.intervals.reserve(entries.size());
    else tier.points.reserve(entries.size());
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const std::string entry_path = fmt::format("{}[{}]", path, i);
      const Json& entry = entries[i];
      const std::size_t arity = intervals ? 3 : 2;
      if (!entry.is_array() || entry.size() != arity)
        Fail(entry_path, intervals ? "expected [start, end, label]" : "expected [time, label]");
      std::string problem;
      if (intervals) {
        problem = labels::AppendInterval(tier, {Number(entry[0], entry_path + "[0]"), Number(entry[1], entry_path + "[1]"),
                                                String(entry[2], entry_path + "[2]")});
      } else {
        problem = labels::AppendPoint(tier, {Number(entry[0], entry_path + "[0]"), String(entry[1], entry_path + "[1]")});
      }
      if (!problem.empty()) Fail(entry_path, (intervals ? "the interval " : "the point ") + problem);
    }
  }

  core::TierKind Kind(const Json& value, const std::string& path) const {
    const std::string kind = String(value, path);
    if (kind == "IntervalTier" || kind == "interval") return core::TierKind::kInterval;
    if (kind == "TextTier" || kind == "PointTier" || kind == "point") return core::TierKind::kPoint;
    Fail(path, fmt::format("expected \"IntervalTier\" or \"TextTier\" (or MFA's \"interval\"/\"point\"), found \"{}\"",
                           kind.substr(0, 40)));
  }

 private:
  const std::string& source_;
};

}  // namespace

bool SniffLabelJson(std::span<const std::uint8_t> head) {
  std::string_view text = StripUtf8Bom(std::string_view(reinterpret_cast<const char*>(head.data()), head.size()));
  text = Trim(text);
  // Other facecap JSON files (take.json, models) have no "tiers" key near the top.
  return !text.empty() && text.front() == '{' && text.find("\"tiers\"") != std::string_view::npos;
}

core::Annotation ParseLabelJson(std::string_view bytes, const std::string& source_name) {
  const std::string_view text = StripUtf8Bom(bytes);
  Json root;
  try {
    root = Json::parse(text.begin(), text.end());
  } catch (const Json::parse_error& error) {
    // nlohmann's byte is the 1-based count of bytes read, i.e. it points at the last byte of the
    // offending token; FormatError offsets are 0-based.
    throw FormatError::AtByte(source_name, error.byte > 0 ? error.byte - 1 : 0,
                              fmt::format("valid JSON ({})", error.what()));
  } catch (const Json::exception& error) {  // e.g. out_of_range for a number like 1e999
    throw FormatError(source_name, {}, fmt::format("valid JSON with finite numbers ({})", error.what()));
  }
  const Reader in(source_name);
  if (!root.is_object()) in.Fail("$", "expected an object with \"tiers\"");
  const auto tiers = root.find("tiers");
  if (tiers == root.end()) in.Fail("$", "missing \"tiers\"");
  core::Annotation annotation;
  if (tiers->is_array()) {  // praatio: {"xmin", "xmax", "tiers": [{"class", "name", "xmin", "xmax", "entries"}]}
    annotation.start_s = in.Number(root, "$", "xmin");
    annotation.end_s = in.Number(root, "$", "xmax");
    annotation.tiers.reserve(tiers->size());
    for (std::size_t t = 0; t < tiers->size(); ++t) {
      const std::string path = fmt::format("tiers[{}]", t);
      const Json& json_tier = (*tiers)[t];
      if (!json_tier.is_object()) in.Fail(path, "expected a tier object");
      core::LabelTier& tier = annotation.tiers.emplace_back();
      const auto kind = json_tier.find("class");
      if (kind == json_tier.end()) in.Fail(path, "missing \"class\"");
      tier.kind = in.Kind(*kind, path + ".class");
      const auto name = json_tier.find("name");
      if (name == json_tier.end()) in.Fail(path, "missing \"name\"");
      tier.name = in.String(*name, path + ".name");
      tier.start_s = json_tier.contains("xmin") ? in.Number(json_tier, path, "xmin") : annotation.start_s;
      tier.end_s = json_tier.contains("xmax") ? in.Number(json_tier, path, "xmax") : annotation.end_s;
      const auto entries = json_tier.find("entries");
      if (entries == json_tier.end()) in.Fail(path, "missing \"entries\"");
      in.Entries(*entries, path + ".entries", tier);
    }
  } else if (tiers->is_object()) {  // MFA: {"start", "end", "tiers": {"words": {"type", "entries"}}}
    annotation.start_s = in.Number(root, "$", "start");
    annotation.end_s = in.Number(root, "$", "end");
    for (const auto& [name, json_tier] : tiers->items()) {
      const std::string path = "tiers." + name;
      if (!json_tier.is_object()) in.Fail(path, "expected a tier object");
      core::LabelTier& tier = annotation.tiers.emplace_back();
      tier.name = name;
      const auto kind = json_tier.find("type");
      tier.kind = kind == json_tier.end() ? core::TierKind::kInterval : in.Kind(*kind, path + ".type");
      tier.start_s = annotation.start_s;
      tier.end_s = annotation.end_s;
      const auto entries = json_tier.find("entries");
      if (entries == json_tier.end()) in.Fail(path, "missing \"entries\"");
      in.Entries(*entries, path + ".entries", tier);
    }
  } else {
    in.Fail("tiers", "expected an array (praatio) or an object (MFA) of tiers");
  }
  if (annotation.end_s < annotation.start_s) in.Fail("$", "the end time lies before the start time");
  labels::FitDomains(annotation);
  return annotation;
}

core::Annotation ReadLabelJson(const std::filesystem::path& path) {
  return ParseLabelJson(ReadFileBytes(path), path.string());
}

std::string SerializeLabelJson(const core::Annotation& annotation) {
  labels::CheckWritable(annotation);
  Json root;
  root["xmin"] = annotation.start_s;
  root["xmax"] = annotation.end_s;
  Json tiers = Json::array();
  for (const core::LabelTier& tier : annotation.tiers) {
    Json entries = Json::array();
    for (const core::Interval& interval : tier.intervals)
      if (tier.kind == core::TierKind::kInterval) entries.push_back(Json::array({interval.start_s, interval.end_s, interval.label}));
    for (const core::PointLabel& point : tier.points)
      if (tier.kind == core::TierKind::kPoint) entries.push_back(Json::array({point.time_s, point.label}));
    tiers.push_back(Json{{"class", tier.kind == core::TierKind::kInterval ? "IntervalTier" : "TextTier"},
                         {"name", tier.name},
                         {"xmin", tier.start_s},
                         {"xmax", tier.end_s},
                         {"entries", std::move(entries)}});
  }
  root["tiers"] = std::move(tiers);
  try {
    return root.dump(2) + "\n";  // doubles are printed shortest-round-trip by nlohmann
  } catch (const Json::type_error& error) {
    throw Error(fmt::format("cannot write the annotation as JSON: a label or tier name is not valid UTF-8 ({})",
                            error.what()));
  }
}

void WriteLabelJson(const core::Annotation& annotation, const std::filesystem::path& path) {
  WriteFileAtomically(path, SerializeLabelJson(annotation));
}

}  // namespace facecap::io

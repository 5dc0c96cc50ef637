#include "viewer/label_edit.h"

#include <algorithm>
#include <array>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::viewer {

namespace {

using Kind = LabelEdit::Kind;

std::string Seconds(double t) { return io::FormatDouble(t) + " s"; }

int TierPosition(const core::Annotation& annotation, const std::string& name) {
  for (int k = 0; k < static_cast<int>(annotation.tiers.size()); ++k)
    if (annotation.tiers[k].name == name) return k;
  return -1;
}

// The tier of `kind` named `name`, or the reason there is none.
std::string FindKind(const core::Annotation& annotation, const std::string& name, core::TierKind kind, const core::LabelTier** out) {
  const core::LabelTier* tier = annotation.FindTier(name);
  if (!tier || tier->kind != kind) return fmt::format("there is no {} tier \"{}\"", core::ToString(kind), name);
  *out = tier;
  return {};
}

std::string NeedIntervals(const core::LabelTier& tier, int index, int count) {
  const int n = static_cast<int>(tier.intervals.size());
  if (index >= 0 && index + count <= n) return {};
  return fmt::format("tier \"{}\" has {} intervals, not interval {}{}", tier.name, n, index, count > 1 ? " and the next" : "");
}

std::string LabelIs(const core::LabelTier& tier, int index, const std::string& expected) {
  const std::string& now = tier.intervals[index].label;
  if (now == expected) return {};
  return fmt::format("interval {} of tier \"{}\" is labelled \"{}\", not \"{}\"", index, tier.name, now, expected);
}

std::string BoundaryAt(const core::LabelTier& tier, int index, double expected) {
  // Exact: the values come from this file and go back into it as doubles, never through text.
  const double now = tier.intervals[index].end_s;
  if (now == expected) return {};
  return fmt::format("the boundary after interval {} of tier \"{}\" is at {}, not {}", index, tier.name, Seconds(now), Seconds(expected));
}

std::string Inside(const core::LabelTier& tier, int index, double t) {
  const core::Interval& interval = tier.intervals[index];
  if (interval.start_s < t && t < interval.end_s) return {};
  return fmt::format("interval {} of tier \"{}\" runs from {} to {}: {} is not inside it", index, tier.name,
                     Seconds(interval.start_s), Seconds(interval.end_s), Seconds(t));
}

std::string PointIs(const core::LabelTier& tier, int index, double t, const std::string* label) {
  const int n = static_cast<int>(tier.points.size());
  if (index < 0 || index >= n) return fmt::format("point tier \"{}\" has {} points, not point {}", tier.name, n, index);
  const core::PointLabel& point = tier.points[index];
  if (point.time_s != t)
    return fmt::format("point {} of tier \"{}\" is at {}, not {}", index, tier.name, Seconds(point.time_s), Seconds(t));
  if (label && point.label != *label)
    return fmt::format("point {} of tier \"{}\" is labelled \"{}\", not \"{}\"", index, tier.name, point.label, *label);
  return {};
}

// Whether a point at t can sit at `index` among the tier's points other than `skip` (the point
// being moved), keeping them strictly ordered and inside the tier's domain.
std::string PointFits(const core::LabelTier& tier, int index, double t, int skip = -1) {
  std::vector<double> others;
  for (int k = 0; k < static_cast<int>(tier.points.size()); ++k)
    if (k != skip) others.push_back(tier.points[k].time_s);
  const int n = static_cast<int>(others.size());
  if (index < 0 || index > n) return fmt::format("point tier \"{}\" has {} points: no place {} for a point", tier.name, n, index);
  if (t < tier.start_s || t > tier.end_s)
    return fmt::format("{} is outside tier \"{}\" ({} to {})", Seconds(t), tier.name, Seconds(tier.start_s), Seconds(tier.end_s));
  if ((index > 0 && !(others[index - 1] < t)) || (index < n && !(t < others[index])))
    return fmt::format("a point at {} would not be point {} of tier \"{}\" (its neighbours are elsewhere)", Seconds(t), index, tier.name);
  return {};
}

std::string Problem(const core::Annotation& annotation, const LabelEdit& edit, bool forward) {
  const core::LabelTier* tier = nullptr;
  std::string problem;
  switch (edit.kind) {
    case Kind::kBoundary:
      if (!(problem = FindKind(annotation, edit.tier, core::TierKind::kInterval, &tier)).empty()) return problem;
      if (!(problem = NeedIntervals(*tier, edit.index, 2)).empty()) return problem;
      return BoundaryAt(*tier, edit.index, forward ? edit.old_s : edit.new_s);
    case Kind::kLabel:
      if (!(problem = FindKind(annotation, edit.tier, core::TierKind::kInterval, &tier)).empty()) return problem;
      if (!(problem = NeedIntervals(*tier, edit.index, 1)).empty()) return problem;
      return LabelIs(*tier, edit.index, forward ? edit.old_label : edit.new_label);
    case Kind::kAddBoundary:
    case Kind::kRemoveBoundary: {
      if (!(problem = FindKind(annotation, edit.tier, core::TierKind::kInterval, &tier)).empty()) return problem;
      // The state with one interval (before adding, after removing) and the state with two.
      const bool split_state = forward == (edit.kind == Kind::kRemoveBoundary);
      const double t = edit.kind == Kind::kAddBoundary ? edit.new_s : edit.old_s;
      const std::string& left = edit.old_label;
      const std::string& right = edit.kind == Kind::kAddBoundary ? edit.new_label : edit.right_label;
      const std::string& whole = edit.kind == Kind::kAddBoundary ? edit.old_label : edit.new_label;
      if (!split_state) {
        if (!(problem = NeedIntervals(*tier, edit.index, 1)).empty()) return problem;
        if (!(problem = Inside(*tier, edit.index, t)).empty()) return problem;
        return LabelIs(*tier, edit.index, whole);
      }
      if (!(problem = NeedIntervals(*tier, edit.index, 2)).empty()) return problem;
      if (!(problem = BoundaryAt(*tier, edit.index, t)).empty()) return problem;
      if (!(problem = LabelIs(*tier, edit.index, left)).empty()) return problem;
      return LabelIs(*tier, edit.index + 1, right);
    }
    case Kind::kInsertTier:
    case Kind::kRemoveTier: {
      if (!edit.tier_content || edit.tier_content->name != edit.tier)
        return fmt::format("the edit of tier \"{}\" does not carry that tier", edit.tier);
      const bool present_state = forward == (edit.kind == Kind::kRemoveTier);
      const int at = TierPosition(annotation, edit.tier);
      if (!present_state) {
        if (at >= 0) return fmt::format("there is already a tier \"{}\" (tier {})", edit.tier, at + 1);
        if (edit.index < 0 || edit.index > static_cast<int>(annotation.tiers.size()))
          return fmt::format("the file has {} tiers: no place {} for tier \"{}\"", annotation.tiers.size(), edit.index + 1, edit.tier);
        return {};
      }
      if (at != edit.index)
        return at < 0 ? fmt::format("there is no tier \"{}\"", edit.tier)
                      : fmt::format("tier \"{}\" is tier {}, not tier {}", edit.tier, at + 1, edit.index + 1);
      if (!SameTier(annotation.tiers[at], *edit.tier_content))
        return fmt::format("tier \"{}\" is no longer what the edit holds (it now has {} {})", edit.tier, annotation.tiers[at].size(),
                           annotation.tiers[at].kind == core::TierKind::kInterval ? "intervals" : "points");
      return {};
    }
    case Kind::kRenameTier: {
      const std::string& from = forward ? edit.tier : edit.new_name;
      const std::string& to = forward ? edit.new_name : edit.tier;
      if (to.empty()) return fmt::format("tier \"{}\" cannot be renamed to an empty name", from);
      if (!annotation.FindTier(from)) return fmt::format("there is no tier \"{}\"", from);
      if (annotation.FindTier(to)) return fmt::format("there is already a tier \"{}\"", to);
      return {};
    }
    case Kind::kAddPoint:
    case Kind::kRemovePoint: {
      if (!(problem = FindKind(annotation, edit.tier, core::TierKind::kPoint, &tier)).empty()) return problem;
      const bool present_state = forward == (edit.kind == Kind::kRemovePoint);
      const double t = edit.kind == Kind::kAddPoint ? edit.new_s : edit.old_s;
      const std::string& label = edit.kind == Kind::kAddPoint ? edit.new_label : edit.old_label;
      return present_state ? PointIs(*tier, edit.index, t, &label) : PointFits(*tier, edit.index, t);
    }
    case Kind::kMovePoint:
      if (!(problem = FindKind(annotation, edit.tier, core::TierKind::kPoint, &tier)).empty()) return problem;
      if (!(problem = PointIs(*tier, edit.index, forward ? edit.old_s : edit.new_s, nullptr)).empty()) return problem;
      return PointFits(*tier, edit.index, forward ? edit.new_s : edit.old_s, edit.index);
    case Kind::kPointLabel:
      if (!(problem = FindKind(annotation, edit.tier, core::TierKind::kPoint, &tier)).empty()) return problem;
      if (edit.index < 0 || edit.index >= static_cast<int>(tier->points.size()))
        return fmt::format("point tier \"{}\" has {} points, not point {}", edit.tier, tier->points.size(), edit.index);
      if (const std::string& expected = forward ? edit.old_label : edit.new_label; tier->points[edit.index].label != expected)
        return fmt::format("point {} of tier \"{}\" is labelled \"{}\", not \"{}\"", edit.index, edit.tier, tier->points[edit.index].label, expected);
      return {};
  }
  return "an unknown kind of label edit";
}

void Split(core::LabelTier& tier, int index, double t, const std::string& left, const std::string& right) {
  core::Interval second{t, tier.intervals[index].end_s, right};
  tier.intervals[index].end_s = t;
  tier.intervals[index].label = left;
  tier.intervals.insert(tier.intervals.begin() + index + 1, std::move(second));
}

void Join(core::LabelTier& tier, int index, const std::string& label) {
  tier.intervals[index].end_s = tier.intervals[index + 1].end_s;
  tier.intervals[index].label = label;
  tier.intervals.erase(tier.intervals.begin() + index + 1);
}

}  // namespace

bool SameTier(const core::LabelTier& a, const core::LabelTier& b) {
  if (a.name != b.name || a.kind != b.kind || a.start_s != b.start_s || a.end_s != b.end_s) return false;
  if (a.intervals.size() != b.intervals.size() || a.points.size() != b.points.size()) return false;
  for (std::size_t k = 0; k < a.intervals.size(); ++k)
    if (a.intervals[k].start_s != b.intervals[k].start_s || a.intervals[k].end_s != b.intervals[k].end_s ||
        a.intervals[k].label != b.intervals[k].label)
      return false;
  for (std::size_t k = 0; k < a.points.size(); ++k)
    if (a.points[k].time_s != b.points[k].time_s || a.points[k].label != b.points[k].label) return false;
  return true;
}

bool LabelEdit::operator==(const LabelEdit& other) const {
  const bool same_content = tier_content.has_value() == other.tier_content.has_value() &&
                            (!tier_content || SameTier(*tier_content, *other.tier_content));
  return kind == other.kind && tier == other.tier && index == other.index && old_s == other.old_s && new_s == other.new_s &&
         old_label == other.old_label && new_label == other.new_label && right_label == other.right_label &&
         new_name == other.new_name && same_content;
}

bool LabelEditFits(const core::Annotation& annotation, const LabelEdit& edit, bool forward, std::string* why) {
  std::string problem = Problem(annotation, edit, forward);
  if (why) *why = problem;
  return problem.empty();
}

void ApplyLabelEdit(core::Annotation& annotation, const LabelEdit& edit, bool forward) {
  std::string why;
  if (!LabelEditFits(annotation, edit, forward, &why)) throw Error("the label edit no longer fits the labels: " + why);
  core::LabelTier* tier = annotation.FindTier(forward || edit.kind != Kind::kRenameTier ? edit.tier : edit.new_name);
  switch (edit.kind) {
    case Kind::kBoundary: {
      const double t = forward ? edit.new_s : edit.old_s;
      tier->intervals[edit.index].end_s = t;
      tier->intervals[edit.index + 1].start_s = t;
      break;
    }
    case Kind::kLabel: tier->intervals[edit.index].label = forward ? edit.new_label : edit.old_label; break;
    case Kind::kAddBoundary:
      forward ? Split(*tier, edit.index, edit.new_s, edit.old_label, edit.new_label) : Join(*tier, edit.index, edit.old_label);
      break;
    case Kind::kRemoveBoundary:
      forward ? Join(*tier, edit.index, edit.new_label) : Split(*tier, edit.index, edit.old_s, edit.old_label, edit.right_label);
      break;
    case Kind::kInsertTier:
    case Kind::kRemoveTier:
      if (forward == (edit.kind == Kind::kInsertTier)) {
        annotation.tiers.insert(annotation.tiers.begin() + edit.index, *edit.tier_content);
        // A tier reaching past the grid widens it, as Praat's domains do.
        annotation.start_s = std::min(annotation.start_s, edit.tier_content->start_s);
        annotation.end_s = std::max(annotation.end_s, edit.tier_content->end_s);
      } else {
        annotation.tiers.erase(annotation.tiers.begin() + edit.index);
      }
      break;
    case Kind::kRenameTier: tier->name = forward ? edit.new_name : edit.tier; break;
    case Kind::kAddPoint:
    case Kind::kRemovePoint: {
      const double t = edit.kind == Kind::kAddPoint ? edit.new_s : edit.old_s;
      const std::string& label = edit.kind == Kind::kAddPoint ? edit.new_label : edit.old_label;
      if (forward == (edit.kind == Kind::kAddPoint)) tier->points.insert(tier->points.begin() + edit.index, {t, label});
      else tier->points.erase(tier->points.begin() + edit.index);
      break;
    }
    case Kind::kMovePoint: tier->points[edit.index].time_s = forward ? edit.new_s : edit.old_s; break;
    case Kind::kPointLabel: tier->points[edit.index].label = forward ? edit.new_label : edit.old_label; break;
  }
}

namespace {

constexpr std::array<std::pair<Kind, const char*>, 11> kOps{{
    {Kind::kBoundary, "boundary"},
    {Kind::kLabel, "label"},
    {Kind::kAddBoundary, "add boundary"},
    {Kind::kRemoveBoundary, "remove boundary"},
    {Kind::kInsertTier, "insert tier"},
    {Kind::kRemoveTier, "remove tier"},
    {Kind::kRenameTier, "rename tier"},
    {Kind::kAddPoint, "add point"},
    {Kind::kRemovePoint, "remove point"},
    {Kind::kMovePoint, "move point"},
    {Kind::kPointLabel, "point label"},
}};

const char* OpName(Kind kind) {
  for (const auto& [k, name] : kOps)
    if (k == kind) return name;
  return "?";
}

nlohmann::json TierToJson(const core::LabelTier& tier) {
  nlohmann::json json{{"name", tier.name}, {"kind", core::ToString(tier.kind)}, {"start", tier.start_s}, {"end", tier.end_s}};
  if (tier.kind == core::TierKind::kInterval) {
    json["intervals"] = nlohmann::json::array();
    for (const auto& interval : tier.intervals) json["intervals"].push_back({interval.start_s, interval.end_s, interval.label});
  } else {
    json["points"] = nlohmann::json::array();
    for (const auto& point : tier.points) json["points"].push_back({point.time_s, point.label});
  }
  return json;
}

core::LabelTier TierFromJson(const nlohmann::json& json) {
  core::LabelTier tier;
  tier.name = json.at("name").get<std::string>();
  const std::string kind = json.at("kind").get<std::string>();
  if (kind != "interval" && kind != "point") throw Error("a tier's \"kind\" must be \"interval\" or \"point\", not \"" + kind + "\"");
  tier.kind = kind == "interval" ? core::TierKind::kInterval : core::TierKind::kPoint;
  tier.start_s = json.at("start").get<double>();
  tier.end_s = json.at("end").get<double>();
  if (tier.kind == core::TierKind::kInterval)
    for (const auto& item : json.at("intervals"))
      tier.intervals.push_back({item.at(0).get<double>(), item.at(1).get<double>(), item.at(2).get<std::string>()});
  else
    for (const auto& item : json.at("points")) tier.points.push_back({item.at(0).get<double>(), item.at(1).get<std::string>()});
  return tier;
}

}  // namespace

nlohmann::json LabelEditToJson(const LabelEdit& edit) {
  nlohmann::json json{{"op", OpName(edit.kind)}, {"tier", edit.tier}};
  switch (edit.kind) {
    case Kind::kBoundary:
    case Kind::kLabel:
      json["interval"] = edit.index;
      if (edit.kind == Kind::kBoundary) json["old"] = edit.old_s, json["new"] = edit.new_s;
      else json["old"] = edit.old_label, json["new"] = edit.new_label;
      break;
    case Kind::kAddBoundary:
      json.update({{"interval", edit.index}, {"time", edit.new_s}, {"left", edit.old_label}, {"right", edit.new_label}});
      break;
    case Kind::kRemoveBoundary:
      json.update({{"interval", edit.index}, {"time", edit.old_s}, {"left", edit.old_label}, {"right", edit.right_label},
                   {"joined", edit.new_label}});
      break;
    case Kind::kInsertTier:
    case Kind::kRemoveTier:
      json["position"] = edit.index;
      json["content"] = edit.tier_content ? TierToJson(*edit.tier_content) : nlohmann::json();
      break;
    case Kind::kRenameTier: json["new name"] = edit.new_name; break;
    case Kind::kAddPoint: json.update({{"point", edit.index}, {"time", edit.new_s}, {"label", edit.new_label}}); break;
    case Kind::kRemovePoint: json.update({{"point", edit.index}, {"time", edit.old_s}, {"label", edit.old_label}}); break;
    case Kind::kMovePoint: json.update({{"point", edit.index}, {"old", edit.old_s}, {"new", edit.new_s}}); break;
    case Kind::kPointLabel: json.update({{"point", edit.index}, {"old", edit.old_label}, {"new", edit.new_label}}); break;
  }
  return json;
}

LabelEdit LabelEditFromJson(const nlohmann::json& json) {
  try {
    LabelEdit edit;
    const std::string op = json.at("op").get<std::string>();
    const auto it = std::find_if(kOps.begin(), kOps.end(), [&](const auto& entry) { return op == entry.second; });
    if (it == kOps.end())
      throw Error("a label edit's \"op\" must be one of \"boundary\", \"label\", \"add boundary\", \"remove boundary\", \"insert tier\", "
                  "\"remove tier\", \"rename tier\", \"add point\", \"remove point\", \"move point\", \"point label\", not \"" + op + "\"");
    edit.kind = it->first;
    edit.tier = json.at("tier").get<std::string>();
    switch (edit.kind) {
      case Kind::kBoundary:
        edit.index = json.at("interval").get<int>();
        edit.old_s = json.at("old").get<double>();
        edit.new_s = json.at("new").get<double>();
        break;
      case Kind::kLabel:
        edit.index = json.at("interval").get<int>();
        edit.old_label = json.at("old").get<std::string>();
        edit.new_label = json.at("new").get<std::string>();
        break;
      case Kind::kAddBoundary:
        edit.index = json.at("interval").get<int>();
        edit.new_s = json.at("time").get<double>();
        edit.old_label = json.at("left").get<std::string>();
        edit.new_label = json.at("right").get<std::string>();
        break;
      case Kind::kRemoveBoundary:
        edit.index = json.at("interval").get<int>();
        edit.old_s = json.at("time").get<double>();
        edit.old_label = json.at("left").get<std::string>();
        edit.right_label = json.at("right").get<std::string>();
        edit.new_label = json.at("joined").get<std::string>();
        break;
      case Kind::kInsertTier:
      case Kind::kRemoveTier:
        edit.index = json.at("position").get<int>();
        edit.tier_content = TierFromJson(json.at("content"));
        break;
      case Kind::kRenameTier: edit.new_name = json.at("new name").get<std::string>(); break;
      case Kind::kAddPoint:
      case Kind::kRemovePoint:
        edit.index = json.at("point").get<int>();
        (edit.kind == Kind::kAddPoint ? edit.new_s : edit.old_s) = json.at("time").get<double>();
        (edit.kind == Kind::kAddPoint ? edit.new_label : edit.old_label) = json.at("label").get<std::string>();
        break;
      case Kind::kMovePoint:
        edit.index = json.at("point").get<int>();
        edit.old_s = json.at("old").get<double>();
        edit.new_s = json.at("new").get<double>();
        break;
      case Kind::kPointLabel:
        edit.index = json.at("point").get<int>();
        edit.old_label = json.at("old").get<std::string>();
        edit.new_label = json.at("new").get<std::string>();
        break;
    }
    return edit;
  } catch (const nlohmann::json::exception& error) {
    throw Error(std::string("a \"studio labels\" edit in take.json: ") + error.what());
  }
}

}  // namespace facecap::viewer

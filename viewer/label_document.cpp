#include "viewer/label_document.h"

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "prep/labels_stage.h"
#include "viewer/take_trim.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

std::optional<TakeSync> FindTakeSync(const prep::SessionContext& context, const TakeData& take) {
  const std::string audio_file = take.info.audio_file.value_or("");
  if (const core::HistoryEntry* fit = take.info.LastEntry(core::Stage::kSync, "offset_s")) {
    TakeSync sync;
    sync.audio_file = fit->details.value("audio_file", audio_file);
    sync.offset_s = fit->details.value("offset_s", 0.0);
    sync.scale = 1.0 + fit->details.value("drift_ppm", 0.0) * 1e-6;
    sync.origin = "prep sync";
    return sync;
  }
  const fs::path truth = context.session_dir / "truth" / take.id / "sync.json";
  if (fs::exists(truth)) {
    try {
      const auto json = nlohmann::json::parse(io::ReadFileBytes(truth));
      TakeSync sync;
      sync.audio_file = json.value("audio_file", audio_file);
      sync.scale = 1.0 + json.value("drift_ppm", 0.0) * 1e-6;
      // The truth gives the audio time of the recorded frame 0; a studio trim moved frame 0 later.
      sync.offset_s = json.at("offset_s").get<double>() + TrimmedSeconds(take.info) * sync.scale;
      sync.origin = "simulator truth";
      return sync;
    } catch (const nlohmann::json::exception& error) {
      throw FormatError(truth.string(), {}, std::string("a sync object: ") + error.what());
    }
  }
  return std::nullopt;
}

std::optional<TakeLabels> TakeLabels::Load(const prep::SessionContext& context, const TakeData& take, std::string* note) {
  const double duration = take.lab.duration_s();
  const fs::path own = take.dir / "labels.TextGrid";
  if (fs::exists(own)) return TakeLabels(io::ReadAnnotation(own), {own, 0.0, 1.0, "takes/" + take.id + "/labels.TextGrid"}, duration, context.visemes);

  std::vector<std::string> looked_for{own.string()};
  // The aligner's output, as prep finds it: per recording (audio time, through the take's sync)
  // or an aligner export's per-take files (take time, docs/aligner.md).
  const std::optional<TakeSync> sync = FindTakeSync(context, take);
  prep::PrepTake prep_take;
  prep_take.id = take.id;
  prep_take.take_dir = take.dir;
  prep_take.info = take.info;
  prep_take.audio_file = sync ? sync->audio_file : take.info.audio_file.value_or("");
  if (const auto found = prep::FindLabelFile(prep_take, context, prep::LabelsOptions{}, &looked_for)) {
    const std::string shown = fs::relative(found->file, context.session_dir).string();
    if (found->time_base == prep::LabelTimeBase::kTake)
      return TakeLabels(io::ReadAnnotation(found->file),
                        {found->file, TrimmedSeconds(take.info), 1.0, shown + " (aligner output, take time)"}, duration,
                        context.visemes);
    if (sync)
      return TakeLabels(io::ReadAnnotation(found->file),
                        {found->file, sync->offset_s, sync->scale, shown + " (" + sync->origin + ")"}, duration,
                        context.visemes);
    looked_for.push_back(shown + " (found, but in its recording's time: it needs the take's sync, run prep)");
  }
  const fs::path truth = context.session_dir / "truth" / take.id / "phones.TextGrid";
  if (fs::exists(truth))
    return TakeLabels(io::ReadAnnotation(truth), {truth, TrimmedSeconds(take.info), 1.0, "truth/" + take.id + "/phones.TextGrid (ground truth)"},
                      duration, context.visemes);
  looked_for.push_back(truth.string());
  if (note) {
    *note = "no labels: looked for";
    for (const auto& name : looked_for) *note += " " + name;
  }
  return std::nullopt;
}

TakeLabels::TakeLabels(core::Annotation annotation, LabelSource source, double duration_s,
                       std::optional<core::VisemeMap> visemes)
    : annotation_(std::move(annotation)), source_(std::move(source)), duration_s_(duration_s), visemes_(std::move(visemes)) {}

std::vector<TakeLabels::Tier> TakeLabels::Tiers() const {
  std::vector<const core::LabelTier*> order;
  for (const char* name : {"words", "phones"})
    if (const auto* tier = annotation_.FindTier(name); tier && tier->kind == core::TierKind::kInterval) order.push_back(tier);
  for (const auto& tier : annotation_.tiers)
    if (std::find(order.begin(), order.end(), &tier) == order.end()) order.push_back(&tier);

  std::vector<Tier> tiers;
  int phones = -1;  // index in `tiers`
  for (const auto* file_tier : order) {
    Tier tier{file_tier->name, true, {}, file_tier->kind, {}, static_cast<int>(file_tier - annotation_.tiers.data())};
    for (int i = 0; i < static_cast<int>(file_tier->points.size()); ++i) {
      const double t = ToTake(file_tier->points[i].time_s);
      if (t >= 0.0 && t <= duration_s_) tier.points.push_back({t, file_tier->points[i].label, i});
    }
    for (int i = 0; i < static_cast<int>(file_tier->intervals.size()); ++i) {
      const auto& interval = file_tier->intervals[i];
      const double start = ToTake(interval.start_s), end = ToTake(interval.end_s);
      if (end <= 0.0 || start >= duration_s_) continue;
      tier.intervals.push_back({start, end, interval.label, i});
    }
    if (file_tier->name == "phones") phones = static_cast<int>(tiers.size());
    tiers.push_back(std::move(tier));
  }
  if (phones >= 0 && visemes_ && !annotation_.FindTier("visemes")) {
    Tier tier{"visemes", false, {}, core::TierKind::kInterval, {}, -1};
    for (const auto& phone : tiers[phones].intervals) {
      std::string label = visemes_->class_name(visemes_->silence_class());
      if (!phone.label.empty() && phone.label != "sil" && phone.label != "_")
        if (auto c = visemes_->Lookup(core::PhoneSet::kEspeakSwedish, phone.label)) label = visemes_->class_name(*c);
      if (!tier.intervals.empty() && tier.intervals.back().label == label)
        tier.intervals.back().end_s = phone.end_s;  // one viseme interval over equal neighbours
      else
        tier.intervals.push_back({phone.start_s, phone.end_s, label, -1});
    }
    tiers.push_back(std::move(tier));
  }
  return tiers;
}

const core::LabelTier& TakeLabels::FileTier(const std::string& name, core::TierKind kind) const {
  const core::LabelTier* tier = annotation_.FindTier(name);
  if (!tier || tier->kind != kind)
    throw Error(fmt::format("{} has no {} tier \"{}\"", source_.path.string(), core::ToString(kind), name));
  return *tier;
}

LabelEdit TakeLabels::PlanBoundaryMove(const std::string& tier_name, int index, double t_s) const {
  const core::LabelTier& tier = FileTier(tier_name);
  if (index < 0 || index + 1 >= static_cast<int>(tier.intervals.size()))
    throw Error(fmt::format("tier \"{}\" has no boundary after interval {}", tier_name, index));
  const auto& left = tier.intervals[index];
  const auto& right = tier.intervals[index + 1];
  constexpr double kMinimum = 0.001;
  LabelEdit edit;
  edit.kind = LabelEdit::Kind::kBoundary;
  edit.tier = tier_name;
  edit.index = index;
  edit.old_s = left.end_s;
  edit.new_s = std::clamp(ToFile(t_s), left.start_s + kMinimum, right.end_s - kMinimum);
  return edit;
}

LabelEdit TakeLabels::PlanLabel(const std::string& tier_name, int index, const std::string& label) const {
  const core::LabelTier& tier = FileTier(tier_name);
  if (index < 0 || index >= static_cast<int>(tier.intervals.size()))
    throw Error(fmt::format("tier \"{}\" has no interval {}", tier_name, index));
  LabelEdit edit;
  edit.kind = LabelEdit::Kind::kLabel;
  edit.tier = tier_name;
  edit.index = index;
  edit.old_label = tier.intervals[index].label;
  edit.new_label = label;
  return edit;
}

double TakeLabels::MoveBoundary(const std::string& tier, int index, double t_s) {
  const LabelEdit edit = PlanBoundaryMove(tier, index, t_s);
  Apply(edit, true);
  return ToTake(edit.new_s);
}

void TakeLabels::SetLabel(const std::string& tier, int index, const std::string& label) { Apply(PlanLabel(tier, index, label), true); }

void TakeLabels::Save() const { WriteLabelFile(annotation_, source_.path); }

}  // namespace facecap::viewer

#include "viewer/take_revert.h"


#include <fmt/format.h>

#include "core/error.h"
#include "core/utc_time.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "viewer/label_document.h"
#include "viewer/take_trim.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

constexpr const char* kUnlabelledOriginal = "markers_unlabelled_original.c3d";

fs::path UnlabelledFile(const RevertPlan& plan) {
  return plan.take_dir / plan.info.markers_unlabelled.value_or("markers_unlabelled.c3d");
}

void CopyAside(const fs::path& file, const fs::path& dir, const std::string& name, std::vector<std::string>& kept) {
  if (!fs::exists(file)) return;
  std::error_code error;
  fs::copy_file(file, dir / name, error);
  if (error) throw IoError(fmt::format("cannot keep {} aside in {}: {}", file.string(), dir.string(), error.message()));
  kept.push_back(name);
}

// Writes `from`'s bytes over `to` atomically (a byte-identical copy).
void RestoreBytes(const fs::path& from, const fs::path& to) { io::WriteFileAtomically(to, io::ReadFileBytes(from)); }

}  // namespace

std::vector<std::string> RevertPlan::Describe() const {
  std::vector<std::string> lines;
  if (markers) lines.push_back(fmt::format("markers.c3d from {} (the recorded markers)", original_markers.filename().string()));
  if (unlabelled) lines.push_back(fmt::format("markers_unlabelled.c3d from {}", kUnlabelledOriginal));
  if (timing) lines.push_back(fmt::format("{} trim{} undone: take.json's frames and timing as recorded", trims, trims == 1 ? "" : "s"));
  if (flag_runs > 0) lines.push_back(fmt::format("{} runs of filled/edited sample flags cleared", flag_runs));
  if (take_labels_origin)
    lines.push_back(fmt::format("takes/{}/labels.TextGrid from {}", take_id, take_labels_origin->lexically_relative(session_dir).generic_string()));
  if (shared_labels)
    lines.push_back(fmt::format("{} label edit{} of this take taken back in {}", shared_labels->edits.size(),
                                shared_labels->edits.size() == 1 ? "" : "s", shared_labels->file));
  return lines;
}

RevertPlan PlanRevert(const core::TakeInfo& info, const fs::path& session_dir, const fs::path& take_dir) {
  RevertPlan plan;
  plan.take_id = info.take_id;
  plan.session_dir = session_dir;
  plan.take_dir = take_dir;
  plan.info = info;
  const std::string id = info.take_id;
  if (fs::exists(take_dir / "audio.wav") || info.HasStage(core::Stage::kSync))
    throw Error(fmt::format("prep has already synced take {} (takes/{}/audio.wav, a \"sync\" entry in its take.json): its audio "
                            "cut and sync fit were made from the edited take's frames, and reverting now would put them out of "
                            "step. Revert takes before prep syncs them.",
                            id, id));
  const auto edits = EntriesSinceRevert(info, core::Stage::kStudioEdit);
  const auto trims = EntriesSinceRevert(info, core::Stage::kStudioTrim);
  plan.marker_saves = static_cast<int>(edits.size());
  plan.trims = static_cast<int>(trims.size());
  plan.flag_runs = info.studio ? info.studio->flags.size() : 0;
  plan.original_markers = take_dir / (info.studio && !info.studio->original_markers.empty() ? info.studio->original_markers
                                                                                            : std::string("markers_original.c3d"));
  if (!edits.empty() || !trims.empty() || plan.flag_runs > 0) {
    if (!fs::exists(plan.original_markers))
      throw Error(fmt::format("take {} was edited in the studio but its recorded markers were not kept ({} is missing): "
                              "there is nothing to revert to",
                              id, plan.original_markers.filename().string()));
    plan.markers = true;
  }
  if (!trims.empty()) {
    const nlohmann::json& first = trims.front()->details;
    if (!first.contains("before") || !first["before"].is_object())
      throw Error(fmt::format("take {} was trimmed by a facecap-studio that did not keep the timing before the trim (its "
                              "\"studio trim\" entry has no \"before\"): take.json's frames and timing cannot be put back",
                              id));
    plan.timing = first["before"];
    plan.unlabelled = fs::exists(take_dir / kUnlabelledOriginal);
  }
  const fs::path take_labels = take_dir / "labels.TextGrid";
  if (auto origin = StudioLabelOrigin(take_labels)) plan.take_labels_origin = *origin;
  else if (!trims.empty() && fs::exists(take_dir / "labels_original.TextGrid"))  // an older studio's trim backup
    plan.take_labels_origin = take_dir / "labels_original.TextGrid";

  std::optional<SavedLabelEdits> saved = SavedLabelEditsOf(info);
  if (saved && !saved->edits.empty() && session_dir / saved->file != take_labels) {
    const fs::path file = session_dir / saved->file;
    if (!fs::exists(file)) throw Error(fmt::format("take {}'s label edits were saved into {}, which is missing now", id, saved->file));
    core::Annotation annotation = io::ReadAnnotation(file);
    for (auto it = saved->edits.rbegin(); it != saved->edits.rend(); ++it) {
      std::string why;
      if (!LabelEditFits(annotation, *it, false, &why))
        throw Error(fmt::format("take {}'s saved label edits no longer fit {} ({}): it was changed since; revert refused so "
                                "that nothing else in it is lost",
                                id, saved->file, why));
      ApplyLabelEdit(annotation, *it, false);
    }
    plan.shared_labels = std::move(saved);
  }
  if (!plan.markers && !plan.timing && !plan.take_labels_origin && !plan.shared_labels && plan.flag_runs == 0)
    throw Error(fmt::format("take {} is as it was recorded: nothing to revert", id));
  return plan;
}

RevertResult RevertTake(const RevertPlan& plan) {
  RevertResult result;
  fs::path aside = plan.take_dir / "studio_reverted" / core::UtcStamp();
  for (int n = 2; fs::exists(aside); ++n) aside = plan.take_dir / "studio_reverted" / (core::UtcStamp() + "-" + std::to_string(n));
  std::error_code error;
  fs::create_directories(aside, error);
  if (error) throw IoError(fmt::format("cannot create {}: {}", aside.string(), error.message()));
  result.kept_aside = aside;

  // Everything the revert replaces is kept first.
  std::vector<std::string> kept;
  const fs::path markers = plan.take_dir / plan.info.markers;
  CopyAside(plan.take_dir / "take.json", aside, "take.json", kept);
  if (plan.markers) CopyAside(markers, aside, plan.info.markers, kept);
  if (plan.unlabelled) CopyAside(UnlabelledFile(plan), aside, UnlabelledFile(plan).filename().string(), kept);
  if (plan.take_labels_origin) CopyAside(plan.take_dir / "labels.TextGrid", aside, "labels.TextGrid", kept);
  const fs::path shared = plan.shared_labels ? plan.session_dir / plan.shared_labels->file : fs::path{};
  if (plan.shared_labels) CopyAside(shared, aside, "shared-" + shared.filename().string(), kept);

  if (plan.markers) {
    RestoreBytes(plan.original_markers, markers);
    result.restored.push_back(plan.info.markers + " from " + plan.original_markers.filename().string());
  }
  if (plan.unlabelled) {
    RestoreBytes(plan.take_dir / kUnlabelledOriginal, UnlabelledFile(plan));
    result.restored.push_back(UnlabelledFile(plan).filename().string() + " from " + kUnlabelledOriginal);
  }
  if (plan.take_labels_origin) {
    const fs::path file = plan.take_dir / "labels.TextGrid";
    RestoreBytes(*plan.take_labels_origin, file);
    NoteStudioLabelWrite(file, *plan.take_labels_origin);
    result.restored.push_back("labels.TextGrid from " + plan.take_labels_origin->lexically_relative(plan.session_dir).generic_string());
  }
  if (plan.shared_labels) {
    core::Annotation annotation = io::ReadAnnotation(shared);
    for (auto it = plan.shared_labels->edits.rbegin(); it != plan.shared_labels->edits.rend(); ++it)
      ApplyLabelEdit(annotation, *it, false);
    const fs::path origin = KeepLabelBackup(shared);
    const fs::path backup = plan.session_dir / plan.shared_labels->backup;
    // The same labels as before the studio: the backup's own bytes (its formatting) go back.
    if (!plan.shared_labels->backup.empty() && fs::exists(backup) &&
        CanonicalLabels(io::ReadAnnotation(backup)) == CanonicalLabels(annotation))
      RestoreBytes(backup, shared);
    else
      WriteLabelFile(annotation, shared);  // in the file's own form
    NoteStudioLabelWrite(shared, origin);
    result.restored.push_back(fmt::format("{} label edits taken back in {}", plan.shared_labels->edits.size(), plan.shared_labels->file));
  }

  core::TakeInfo info = plan.timing ? WithTiming(plan.info, *plan.timing) : plan.info;
  if (info.studio) info.studio->flags.clear();
  nlohmann::json restored = result.restored;
  info.AddHistory(core::Stage::kStudioRevert,
                  {{"kept_aside", aside.lexically_relative(plan.session_dir).generic_string()},
                   {"kept", kept},
                   {"restored", restored},
                   {"trims_undone", plan.trims},
                   {"edit_saves_undone", plan.marker_saves},
                   {"label_edits_undone", plan.shared_labels ? plan.shared_labels->edits.size() : 0},
                   {"flag_runs_cleared", plan.flag_runs}});
  info.Save(plan.take_dir / "take.json");
  result.info = std::move(info);
  return result;
}

}  // namespace facecap::viewer

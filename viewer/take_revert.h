#pragma once
// "Revert to recorded": a take brought back to what was recorded, as plain functions (no Qt).
//
//   - markers.c3d ← markers_original.c3d (kept by the studio's first save), byte for byte, and
//     markers_unlabelled.c3d ← markers_unlabelled_original.c3d after a trim;
//   - take.json: the timing keys as they were before the first trim since the last revert (the
//     "before" object of its "studio trim" entry, take_trim.h TimingOf), the studio flag runs
//     cleared, and a "studio revert" history entry; entries before it stay as the record of what
//     was done, and later lookups (saved label edits, trimmed seconds) start after it;
//   - labels: a take-time takes/<id>/labels.TextGrid gets back the backup its studio writes
//     started from; in a label file shared with other takes (the aligner's labels/<audio>.TextGrid)
//     only this take's saved label edits are taken back, newest first, and when that gives the
//     backup's labels the backup's own bytes are written back;
//   - the files it replaces are first copied to takes/<id>/studio_reverted/<UTC time>/.
// It is refused, with the reason, when prep has already synced the take (its audio cut and sync
// fit hang on the edited frames), when the recorded markers were not kept, when a trim's entry
// lacks its "before" timing (written by an older studio), when this take's label edits no longer
// fit the shared label file, and when there is nothing to revert.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/take_info.h"
#include "viewer/label_history.h"

namespace facecap::viewer {

struct RevertPlan {
  std::string take_id;
  std::filesystem::path session_dir, take_dir;
  core::TakeInfo info;                                 // take.json as on disk
  std::filesystem::path original_markers;              // markers_original.c3d
  bool markers = false;                                // markers.c3d ← original_markers
  bool unlabelled = false;                             // markers_unlabelled.c3d ← its original
  std::optional<nlohmann::json> timing;                // take.json timing before the trims
  int trims = 0;
  int marker_saves = 0;                                // "studio edit" entries undone
  std::size_t flag_runs = 0;
  std::optional<std::filesystem::path> take_labels_origin;  // takes/<id>/labels.TextGrid ← this
  std::optional<SavedLabelEdits> shared_labels;             // taken back in that file
  // One line per thing the revert does, for the confirmation.
  std::vector<std::string> Describe() const;
};

// Throws facecap::Error saying why the take in `take_dir` (its take.json `info`, as on disk)
// cannot be reverted. Cheap (reads take.json-sized files only): fine on the UI thread.
RevertPlan PlanRevert(const core::TakeInfo& info, const std::filesystem::path& session_dir,
                      const std::filesystem::path& take_dir);

struct RevertResult {
  std::filesystem::path kept_aside;  // takes/<id>/studio_reverted/<time>/
  core::TakeInfo info;               // take.json as written
  std::vector<std::string> restored; // what was put back
};
// Does it. Throws IoError/Error; the files kept aside are written first, so a failure part-way
// leaves every replaced file in kept_aside.
RevertResult RevertTake(const RevertPlan& plan);

}  // namespace facecap::viewer

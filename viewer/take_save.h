#pragma once
// Saving the open take: the one function behind the cleaning panel's "Save take", File ▸ Save
// take (Ctrl+S) and the Save button of the unsaved-changes prompt.
#include <QObject>
#include <QString>

#include "core/take_info.h"

namespace facecap::viewer {

class BackgroundJob;
class StudioContext;

// Writes the open take's unsaved changes on a worker thread:
//   - marker edits and trims: SaveTakeEdits (markers.c3d after keeping markers_original.c3d,
//     take.json's flag runs and "studio edit" / "studio trim" entries, the unlabelled markers and
//     take-time labels cut with a trim);
//   - label edits: the label file (after KeepLabelBackup, so the file as it was before the studio
//     stays in studio_originals/) and a "studio labels" history entry listing every label edit
//     of this take in effect in the file, with the values before and after (label_history.h);
//   - after a trim, the catalog row's timing, and the take is opened again from its files.
// Only what changed is written (a take with only label edits keeps its markers.c3d untouched);
// an unmodified take is written as it is. While the save runs, edits are refused
// (StudioContext::saving); when it is done the undo stack is marked clean, which removes the
// crash journal, and StudioContext::TakeSaved says what was written. Returns the job
// (Finished(ok, error); errors are also reported), nullptr after reporting why nothing started
// (no take, a take outside a session, a save or a take load still running).
BackgroundJob* SaveOpenTake(StudioContext* context, QObject* parent);

// Puts take.json's timing into the take's catalog row (frames, duration, start, dropped rows)
// and its events: moved by −shift_s and cut to the take (after a trim), or, with
// `events_from_info`, those of take.json's recording (after a revert). Returns "" or a note
// ("; the catalog was not updated: …") to show after the result.
QString UpdateCatalogTiming(StudioContext* context, const core::TakeInfo& info, double shift_s, bool events_from_info);

}  // namespace facecap::viewer

#pragma once
// Label edits as plain data (no Qt): what the undo stack, the crash journal and take.json's
// "studio labels" history entries hold, how an edit is applied to or taken back from a label
// file's annotation, and the backups the studio keeps before it rewrites a label file.
//
// An edit names the file's own tier and interval index and its values in the file's own time
// (audio time for the aligner's labels/<audio>.TextGrid), so it stays valid whatever the take's
// sync or trims do to take time, and it carries the value before and after, so it can be undone
// from the file alone after the take is reopened.
//
// Backups: before the studio first rewrites a label file it copies it into `studio_originals/`
// beside it (labels/session.TextGrid → labels/studio_originals/session.TextGrid); an existing
// backup is never overwritten. The studio notes what it last wrote in
// `studio_originals/<name>.studio-written` ({"bytes", "crc32c", "origin": backup name}); when the file holds something
// else at the next rewrite (the aligner ran again, or someone edited it), that content becomes a
// new backup generation (`session.2.TextGrid`, `session.3.TextGrid`, …), so every version that
// did not come from the studio stays recoverable. prep never sees the folder (it looks for
// labels/<stem>.<ext> only).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/annotation.h"
#include "core/take_info.h"

namespace facecap::viewer {

struct LabelEdit {
  enum class Kind { kBoundary, kLabel };
  Kind kind = Kind::kBoundary;
  std::string tier;
  // kBoundary: the boundary between intervals `index` and `index + 1` (their end/start, file
  // seconds). kLabel: the label of interval `index`.
  int index = 0;
  double old_s = 0.0, new_s = 0.0;
  std::string old_label, new_label;
  bool operator==(const LabelEdit&) const = default;
};

// Applies the edit (`forward`) or takes it back on `annotation`. Throws facecap::Error naming the
// tier and interval when the tier or interval does not exist, or when the current value is not the
// one the edit starts from (old for forward, new when taking it back): the file changed since.
void ApplyLabelEdit(core::Annotation& annotation, const LabelEdit& edit, bool forward);
// The same check without changing anything; the reason in `why` when false.
bool LabelEditFits(const core::Annotation& annotation, const LabelEdit& edit, bool forward, std::string* why = nullptr);

// {"op": "boundary", "tier", "interval", "old", "new"} (seconds) or {"op": "label", …} (text).
nlohmann::json LabelEditToJson(const LabelEdit& edit);
// Throws facecap::Error when `json` is not such an object.
LabelEdit LabelEditFromJson(const nlohmann::json& json);

// take.json history entries of `stage` after the last "studio revert" entry (what a revert has not
// already taken back), oldest first.
std::vector<const core::HistoryEntry*> EntriesSinceRevert(const core::TakeInfo& info, core::Stage stage);

// The label edits in effect in a file, as the last "studio labels" entry since the last revert
// lists them: {"file" (session-relative), "backup", "edits": [...oldest first], "edits_saved"}.
struct SavedLabelEdits {
  std::string file;    // session-relative, e.g. "labels/session.TextGrid"
  std::string backup;  // session-relative backup holding the file before the studio's first write
  std::vector<LabelEdit> edits;
};
// nullopt without such an entry. Throws facecap::Error for an entry that does not parse.
std::optional<SavedLabelEdits> SavedLabelEditsOf(const core::TakeInfo& info);
// The details of a "studio labels" entry: every edit in effect (oldest first) and how many of them
// this save added or took back.
nlohmann::json LabelHistoryDetails(const SavedLabelEdits& saved, int changed_in_this_save);

// `file`'s backup folder (studio_originals/ beside it) and its backup generations, oldest first.
std::filesystem::path LabelBackupDir(const std::filesystem::path& file);
std::vector<std::filesystem::path> LabelBackups(const std::filesystem::path& file);
// Before the studio rewrites `file`: makes sure its current content is in a backup (the rules
// above) and returns the backup that holds the content the studio's writes start from (the
// backup equal to it, or the one noted with the studio's last write when the file is that write).
// Throws IoError when the file cannot be read or the backup not written.
std::filesystem::path KeepLabelBackup(const std::filesystem::path& file);
// After the studio wrote `file`: records its size and CRC-32C as the studio's own write, and
// `origin` (what KeepLabelBackup returned) as the content it came from.
void NoteStudioLabelWrite(const std::filesystem::path& file, const std::filesystem::path& origin);
// The backup `file` came from when it holds the studio's last write; nullopt when it holds
// anything else (never rewritten by the studio, or changed since).
std::optional<std::filesystem::path> StudioLabelOrigin(const std::filesystem::path& file);
// `annotation` as a canonical text (TextGrid, long form), to compare annotations read from any format.
std::string CanonicalLabels(const core::Annotation& annotation);

}  // namespace facecap::viewer

#pragma once
// Label edits in take.json (the "studio labels" history entries: what the edits are, as
// viewer/label_edit.h describes them) and the backups the studio keeps before it rewrites a label file.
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
#include "viewer/label_edit.h"

namespace facecap::viewer {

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

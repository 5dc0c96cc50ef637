#include "viewer/label_history.h"

#include <algorithm>

#include <fmt/format.h>

#include "acquisition/recorder/journal.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/textgrid.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

std::vector<const core::HistoryEntry*> EntriesSinceRevert(const core::TakeInfo& info, core::Stage stage) {
  std::vector<const core::HistoryEntry*> entries;
  for (const core::HistoryEntry& entry : info.history) {
    if (entry.stage == core::Stage::kStudioRevert) entries.clear();
    else if (entry.stage == stage) entries.push_back(&entry);
  }
  return entries;
}

std::optional<SavedLabelEdits> SavedLabelEditsOf(const core::TakeInfo& info) {
  const auto entries = EntriesSinceRevert(info, core::Stage::kStudioLabels);
  if (entries.empty()) return std::nullopt;
  const nlohmann::json& details = entries.back()->details;
  SavedLabelEdits saved;
  saved.file = details.value("file", "");
  saved.backup = details.value("backup", "");
  if (saved.file.empty()) throw Error("take.json: a \"studio labels\" history entry without \"file\"");
  if (const auto edits = details.find("edits"); edits != details.end() && edits->is_array())
    for (const auto& item : *edits) saved.edits.push_back(LabelEditFromJson(item));
  return saved;
}

nlohmann::json LabelHistoryDetails(const SavedLabelEdits& saved, int changed_in_this_save) {
  nlohmann::json edits = nlohmann::json::array();
  for (const LabelEdit& edit : saved.edits) edits.push_back(LabelEditToJson(edit));
  return {{"file", saved.file}, {"backup", saved.backup}, {"edits", std::move(edits)}, {"edits_saved", changed_in_this_save}};
}

fs::path LabelBackupDir(const fs::path& file) { return file.parent_path() / "studio_originals"; }

namespace {

fs::path Generation(const fs::path& file, int n) {
  if (n == 1) return LabelBackupDir(file) / file.filename();
  return LabelBackupDir(file) / (file.stem().string() + "." + std::to_string(n) + file.extension().string());
}

fs::path WrittenNote(const fs::path& file) { return LabelBackupDir(file) / (file.filename().string() + ".studio-written"); }

nlohmann::json Fingerprint(const std::string& bytes) {
  return {{"bytes", bytes.size()}, {"crc32c", acq::Crc32c(bytes)}};
}

}  // namespace

std::vector<fs::path> LabelBackups(const fs::path& file) {
  std::vector<fs::path> backups;
  for (int n = 1; fs::exists(Generation(file, n)); ++n) backups.push_back(Generation(file, n));
  return backups;
}

namespace {

// The note's origin when `current` is what the studio last wrote, else empty.
fs::path NotedOrigin(const fs::path& file, const std::string& current) {
  if (!fs::exists(WrittenNote(file))) return {};
  try {
    const auto note = nlohmann::json::parse(io::ReadFileBytes(WrittenNote(file)));
    if (note.value("bytes", std::uint64_t{0}) != current.size() || note.value("crc32c", std::uint32_t{0}) != acq::Crc32c(current))
      return {};
    const fs::path origin = LabelBackupDir(file) / note.value("origin", "");
    return fs::is_regular_file(origin) ? origin : fs::path{};
  } catch (const nlohmann::json::exception&) {
    return {};  // an unreadable note only costs a redundant backup
  }
}

}  // namespace

fs::path KeepLabelBackup(const fs::path& file) {
  const std::string current = io::ReadFileBytes(file);
  // The studio's own last write is not a version to keep: its edits are in take.json.
  if (fs::path origin = NotedOrigin(file, current); !origin.empty()) return origin;
  const std::vector<fs::path> backups = LabelBackups(file);
  for (auto it = backups.rbegin(); it != backups.rend(); ++it)
    if (io::ReadFileBytes(*it) == current) return *it;
  const fs::path backup = Generation(file, static_cast<int>(backups.size()) + 1);
  std::error_code error;
  fs::create_directories(backup.parent_path(), error);
  if (error) throw IoError(fmt::format("cannot create {} for the label backup: {}", backup.parent_path().string(), error.message()));
  io::WriteFileAtomically(backup, current);
  return backup;
}

void NoteStudioLabelWrite(const fs::path& file, const fs::path& origin) {
  nlohmann::json note = Fingerprint(io::ReadFileBytes(file));
  note["origin"] = origin.filename().string();
  io::WriteFileAtomically(WrittenNote(file), note.dump() + "\n");
}

std::optional<fs::path> StudioLabelOrigin(const fs::path& file) {
  if (!fs::exists(file)) return std::nullopt;
  fs::path origin = NotedOrigin(file, io::ReadFileBytes(file));
  if (origin.empty()) return std::nullopt;
  return origin;
}

std::string CanonicalLabels(const core::Annotation& annotation) { return io::SerializeTextGrid(annotation); }

}  // namespace facecap::viewer

#include "viewer/label_history.h"

#include <algorithm>

#include <fmt/format.h>

#include "acquisition/recorder/journal.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/textgrid.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

core::LabelTier* IntervalTier(core::Annotation& annotation, const std::string& name) {
  core::LabelTier* tier = annotation.FindTier(name);
  return tier && tier->kind == core::TierKind::kInterval ? tier : nullptr;
}

// Where the edit applies, or the reason it cannot.
std::string Locate(const core::Annotation& annotation, const LabelEdit& edit, const core::LabelTier** out) {
  const core::LabelTier* tier = annotation.FindTier(edit.tier);
  if (!tier || tier->kind != core::TierKind::kInterval) return fmt::format("there is no interval tier \"{}\"", edit.tier);
  const int n = static_cast<int>(tier->intervals.size());
  const int needed = edit.kind == LabelEdit::Kind::kBoundary ? edit.index + 2 : edit.index + 1;
  if (edit.index < 0 || needed > n)
    return fmt::format("tier \"{}\" has {} intervals, not interval {}{}", edit.tier, n, edit.index,
                       edit.kind == LabelEdit::Kind::kBoundary ? " and the next" : "");
  *out = tier;
  return {};
}

}  // namespace

bool LabelEditFits(const core::Annotation& annotation, const LabelEdit& edit, bool forward, std::string* why) {
  const core::LabelTier* tier = nullptr;
  std::string problem = Locate(annotation, edit, &tier);
  if (problem.empty()) {
    if (edit.kind == LabelEdit::Kind::kBoundary) {
      // Exact: the values come from this file and go back into it as doubles, never through text.
      const double expected = forward ? edit.old_s : edit.new_s;
      const double now = tier->intervals[edit.index].end_s;
      if (now != expected)
        problem = fmt::format("the boundary after interval {} of tier \"{}\" is at {} s, not {} s", edit.index, edit.tier,
                              io::FormatDouble(now), io::FormatDouble(expected));
    } else {
      const std::string& expected = forward ? edit.old_label : edit.new_label;
      const std::string& now = tier->intervals[edit.index].label;
      if (now != expected)
        problem = fmt::format("interval {} of tier \"{}\" is labelled \"{}\", not \"{}\"", edit.index, edit.tier, now, expected);
    }
  }
  if (why) *why = problem;
  return problem.empty();
}

void ApplyLabelEdit(core::Annotation& annotation, const LabelEdit& edit, bool forward) {
  std::string why;
  if (!LabelEditFits(annotation, edit, forward, &why)) throw Error("the label edit no longer fits the labels: " + why);
  core::LabelTier& tier = *IntervalTier(annotation, edit.tier);
  if (edit.kind == LabelEdit::Kind::kBoundary) {
    const double t = forward ? edit.new_s : edit.old_s;
    tier.intervals[edit.index].end_s = t;
    tier.intervals[edit.index + 1].start_s = t;
  } else {
    tier.intervals[edit.index].label = forward ? edit.new_label : edit.old_label;
  }
}

nlohmann::json LabelEditToJson(const LabelEdit& edit) {
  nlohmann::json json{{"op", edit.kind == LabelEdit::Kind::kBoundary ? "boundary" : "label"},
                      {"tier", edit.tier},
                      {"interval", edit.index}};
  if (edit.kind == LabelEdit::Kind::kBoundary) {
    json["old"] = edit.old_s;
    json["new"] = edit.new_s;
  } else {
    json["old"] = edit.old_label;
    json["new"] = edit.new_label;
  }
  return json;
}

LabelEdit LabelEditFromJson(const nlohmann::json& json) {
  try {
    LabelEdit edit;
    const std::string op = json.at("op").get<std::string>();
    if (op != "boundary" && op != "label") throw Error("a label edit's \"op\" must be \"boundary\" or \"label\", not \"" + op + "\"");
    edit.kind = op == "boundary" ? LabelEdit::Kind::kBoundary : LabelEdit::Kind::kLabel;
    edit.tier = json.at("tier").get<std::string>();
    edit.index = json.at("interval").get<int>();
    if (edit.kind == LabelEdit::Kind::kBoundary) {
      edit.old_s = json.at("old").get<double>();
      edit.new_s = json.at("new").get<double>();
    } else {
      edit.old_label = json.at("old").get<std::string>();
      edit.new_label = json.at("new").get<std::string>();
    }
    return edit;
  } catch (const nlohmann::json::exception& error) {
    throw Error(std::string("a \"studio labels\" edit in take.json: ") + error.what());
  }
}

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

#pragma once
// The one overwrite rule of every facecap command (docs/data-safety.md):
//  1. an output never lands on one of the command's own inputs, and never on a session's recorded
//     data (session.json, layout.json, prompts.tsv, catalog.sqlite, takes/, audio/, labels/,
//     truth/) — not even with --force; commands whose job is to write into a session (record,
//     recover, audio import, the studio's save) write there through their own workflow, not here;
//  2. an output that already exists (a file, or a folder that is not empty) is replaced only when
//     the user says so (`--force`); without it the command stops before any work, naming the path.
// Both checks run before the command starts working, so a refused command has written nothing.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace facecap::io {

struct OutputCheck {
  std::string option;                         // how the user named it, e.g. "--out" or "OUT"
  std::vector<std::filesystem::path> inputs;  // files or folders the command reads
  bool force = false;                         // --force: an existing output may be replaced
};

// A regular-file output. Throws OptionsError naming `check.option`, the path and the rule broken.
void CheckOutputFile(const std::filesystem::path& out, const OutputCheck& check);
// A folder output: it must not be a file, and must not contain or lie inside an input. An
// existing, non-empty folder needs --force (its files are then replaced, others left alone).
void CheckOutputFolder(const std::filesystem::path& out, const OutputCheck& check);

// Why `path` is part of a session's recorded data ("takes/ of session /x/s1"), or nothing.
// Looks for the nearest folder holding a session.json at or above the path.
std::optional<std::string> SessionDataReason(const std::filesystem::path& path);

// The folder of a session: holds a session.json.
bool IsSessionFolder(const std::filesystem::path& folder);

}  // namespace facecap::io

#pragma once
// A new, empty session folder in the layout `facecap record` records into
// (docs/session-layout.md): session.json, an empty takes/ and the catalog with its schema, so the
// studio, `facecap record --session DIR` and prep all accept it before the first take.
#include <filesystem>
#include <string>
#include <vector>

#include "core/session.h"

namespace facecap::acq {

// What a new session gets unless the caller says otherwise: the folder's name, today's date, the
// built-in paper29 layout, every emotion; no prompt list (the recorder then uses the default one).
core::SessionInfo DefaultSessionInfo(const std::filesystem::path& session_dir);

// The file name a prompt list given to CreateSession gets in the session (what `facecap simulate`
// writes too; SessionInfo::prompts names it).
inline constexpr const char* kSessionPromptsFileName = "prompts.tsv";

// Throws what CreateSession would refuse `session_dir` with, writing nothing: an empty path, a
// path that is a file, a folder that is already a session ("open it instead"), a non-empty folder
// that is not a session, and a place that cannot be written (IoError/Error naming the path). For
// callers that check a form before creating (the studio's New session dialog).
void CheckNewSessionFolder(const std::filesystem::path& session_dir);

// Creates `session_dir` (and missing parents) or fills an existing empty folder with
// session.json (`info`, Check()ed first), takes/ and catalog.sqlite. Refuses, before writing
// anything, what CheckNewSessionFolder refuses. A non-empty `prompt_file` is copied byte for byte
// to kSessionPromptsFileName (the caller sets info.prompts to that and checks the file parses).
// When writing fails halfway, what was created is removed again.
void CreateSession(const std::filesystem::path& session_dir, const core::SessionInfo& info,
                   const std::filesystem::path& prompt_file = {});

// What may change in an existing session's session.json: the description, not what its takes were
// recorded and prepared with (layout, rates, audio channels and prompt list stay as they are).
struct SessionDetails {
  std::string name, actor, date, tracker, notes;
  std::vector<std::string> emotions;  // each a core::Emotion name
};
SessionDetails DetailsOf(const core::SessionInfo& info);

// Writes `details` into `session_dir`/session.json (atomic; every other field and unknown keys
// kept). Refuses, writing nothing, a folder without session.json, an empty name or emotion list,
// an unknown emotion, and dropping an emotion the catalog has takes in
// (Error naming the emotion, how many takes and the first of them; the catalog is opened for that,
// and created with its schema when absent, as the studio does on opening). Returns the new info.
core::SessionInfo UpdateSessionDetails(const std::filesystem::path& session_dir, const SessionDetails& details);

}  // namespace facecap::acq

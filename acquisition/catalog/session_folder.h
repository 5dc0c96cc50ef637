#pragma once
// A new, empty session folder in the layout `facecap record` records into
// (docs/session-layout.md): session.json, an empty takes/ and the catalog with its schema, so the
// studio, `facecap record --session DIR` and prep all accept it before the first take.
#include <filesystem>

#include "core/session.h"

namespace facecap::acq {

// What a new session gets unless the caller says otherwise: the folder's name, today's date, the
// built-in paper29 layout, every emotion; no prompt list (the recorder then uses the default one).
core::SessionInfo DefaultSessionInfo(const std::filesystem::path& session_dir);

// Creates `session_dir` (and missing parents) or fills an existing empty folder with
// session.json (`info`, Check()ed first), takes/ and catalog.sqlite. Refuses, before writing
// anything, a path that is a file, a folder that is already a session ("open it instead"), a
// non-empty folder that is not a session, and a place that cannot be written (IoError/Error naming
// the path). When writing fails halfway, what was created is removed again.
void CreateSession(const std::filesystem::path& session_dir, const core::SessionInfo& info);

}  // namespace facecap::acq

#include "acquisition/catalog/session_folder.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "acquisition/catalog/catalog.h"
#include "core/emotion.h"
#include "core/error.h"

namespace facecap::acq {

namespace fs = std::filesystem;

core::SessionInfo DefaultSessionInfo(const fs::path& session_dir) {
  core::SessionInfo info;
  info.name = fs::absolute(session_dir).lexically_normal().filename().string();
  if (info.name.empty()) info.name = fs::absolute(session_dir).lexically_normal().parent_path().filename().string();
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm local{};
  localtime_r(&now, &local);
  char date[16];
  std::strftime(date, sizeof(date), "%Y-%m-%d", &local);
  info.date = date;
  info.marker_layout = "paper29";  // data/layouts/paper29.json (prep::LoadSessionContext falls back to it)
  for (core::Emotion e : core::kAllEmotions) info.emotions.emplace_back(core::ToString(e));
  return info;
}

namespace {

// The folders CreateSession has to make for `dir`, outermost first (empty when it exists).
std::vector<fs::path> MissingFolders(const fs::path& dir) {
  std::error_code ec;
  std::vector<fs::path> missing;
  fs::path existing = dir;
  while (!existing.empty() && !fs::exists(existing, ec)) {
    missing.insert(missing.begin(), existing);
    if (existing == existing.parent_path()) break;
    existing = existing.parent_path();
  }
  return missing;
}

}  // namespace

void CheckNewSessionFolder(const fs::path& session_dir) {
  if (session_dir.empty()) throw OptionsError("no session folder given");
  const fs::path dir = fs::absolute(session_dir).lexically_normal();
  std::error_code ec;
  // Every refusal comes before the first write, so a bad path leaves the disk as it was.
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw IoError(fmt::format("{} is a file, not a folder: choose a new or empty folder for the session", dir.string()));
  const bool existed = fs::is_directory(dir, ec);
  if (existed) {
    if (fs::exists(dir / "session.json", ec))
      throw Error(fmt::format("{} is already a session (it has session.json): open it instead. Nothing was changed.",
                              dir.string()));
    if (!fs::is_empty(dir, ec) || ec)
      throw Error(fmt::format("{} is not empty and not a session: choose a new or empty folder. Nothing was changed.",
                              dir.string()));
  }
  // The nearest existing folder must be writable.
  const std::vector<fs::path> missing = MissingFolders(dir);
  const fs::path existing = missing.empty() ? dir : missing.front().parent_path();
  if (!fs::is_directory(existing, ec))
    throw IoError(fmt::format("cannot create {}: {} is not a folder. Nothing was changed.", dir.string(), existing.string()));
  if (::access(existing.c_str(), W_OK | X_OK) != 0)
    throw IoError(fmt::format("cannot create the session {}: {} is not writable. Nothing was changed.", dir.string(),
                              existing.string()));
}

void CreateSession(const fs::path& session_dir, const core::SessionInfo& info, const fs::path& prompt_file) {
  info.Check();
  // Every refusal comes before the first write, so a bad path leaves the disk as it was.
  CheckNewSessionFolder(session_dir);
  if (!prompt_file.empty() && !fs::is_regular_file(prompt_file))
    throw IoError(fmt::format("cannot read the prompt list {}: no such file. Nothing was changed.", prompt_file.string()));
  const fs::path dir = fs::absolute(session_dir).lexically_normal();
  const std::vector<fs::path> missing = MissingFolders(dir);
  std::error_code ec;
  try {
    for (const fs::path& folder : missing) {
      fs::create_directory(folder, ec);
      if (ec) throw IoError(fmt::format("cannot create {}: {}", folder.string(), ec.message()));
    }
    info.Save(dir / "session.json");
    fs::create_directory(dir / "takes", ec);
    if (ec) throw IoError(fmt::format("cannot create {}: {}", (dir / "takes").string(), ec.message()));
    Catalog::Open(dir);  // creates catalog.sqlite with its schema
    if (!prompt_file.empty()) {
      fs::copy_file(prompt_file, dir / kSessionPromptsFileName, ec);
      if (ec)
        throw IoError(fmt::format("cannot copy the prompt list {} into {}: {}", prompt_file.string(), dir.string(),
                                  ec.message()));
    }
  } catch (...) {
    // Undo what this call created: the new folders, or the files put into the empty one.
    std::error_code ignored;
    if (!missing.empty()) {
      fs::remove_all(missing.front(), ignored);
    } else {
      for (const auto& entry : fs::directory_iterator(dir, ignored)) fs::remove_all(entry.path(), ignored);
    }
    throw;
  }
}

SessionDetails DetailsOf(const core::SessionInfo& info) {
  return SessionDetails{info.name, info.actor, info.date, info.tracker, info.notes, info.emotions};
}

core::SessionInfo UpdateSessionDetails(const fs::path& session_dir, const SessionDetails& details) {
  const fs::path file = session_dir / "session.json";
  if (!fs::is_regular_file(file))
    throw IoError(fmt::format("{} is not a session: it has no session.json. Nothing was changed.", session_dir.string()));
  core::SessionInfo info = core::SessionInfo::Load(file);
  info.name = details.name;
  info.actor = details.actor;
  info.date = details.date;
  info.tracker = details.tracker;
  info.notes = details.notes;
  info.emotions = details.emotions;
  if (info.name.empty()) throw OptionsError("session name: must not be empty. Nothing was changed.");
  if (info.emotions.empty()) throw OptionsError("emotions: a session records at least one. Nothing was changed.");
  for (const std::string& emotion : info.emotions)
    if (!core::ParseEmotion(emotion)) {
      std::string known;
      for (core::Emotion e : core::kAllEmotions) known += (known.empty() ? "" : ", ") + std::string(core::ToString(e));
      throw OptionsError(fmt::format("emotions: '{}' is not one of {}. Nothing was changed.", emotion, known));
    }
  info.Check();
  // Takes recorded in an emotion keep it in the session: prep and training look emotions up there.
  std::map<std::string, std::vector<std::string>> takes_by_emotion;
  for (const TakeRow& row : Catalog::Open(session_dir).Takes()) takes_by_emotion[row.emotion].push_back(row.id);
  for (const auto& [emotion, takes] : takes_by_emotion) {
    if (emotion.empty() || std::find(info.emotions.begin(), info.emotions.end(), emotion) != info.emotions.end()) continue;
    throw Error(fmt::format("cannot drop emotion '{}' from {}: the catalog has {} take{} in it ({}{}). Nothing was "
                            "changed.",
                            emotion, session_dir.string(), takes.size(), takes.size() == 1 ? "" : "s", takes.front(),
                            takes.size() > 1 ? ", …" : ""));
  }
  info.Save(file);
  return info;
}

}  // namespace facecap::acq

#pragma once
// An open session folder (docs/session-layout.md): session.json, its layout and FAP map (through
// prep's own loader, so the studio sees the session exactly as prep does) and the SQLite catalog.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "acquisition/catalog/catalog.h"
#include "prep/prep_take.h"

namespace facecap::viewer {

// The newest session.json version this studio understands (take.json: core::TakeInfo::kVersion).
inline constexpr int kSessionFormatVersion = 1;

class SessionDocument {
 public:
  // Opens `dir`. Checks session.json (exists, valid JSON, format version not newer than
  // kSessionFormatVersion) and loads the layout before touching anything; only then opens the
  // catalog, creating it from the take folders when absent (as `facecap takes` does) and adding
  // take folders it lacks. Throws facecap::Error with a message naming the file and the problem.
  static std::unique_ptr<SessionDocument> Open(const std::filesystem::path& dir);

  const std::filesystem::path& dir() const { return context_.session_dir; }
  const prep::SessionContext& context() const { return context_; }
  acq::Catalog& catalog() { return catalog_; }
  // Lines the catalog rebuild reported (unreadable take.json files, replaced values).
  const std::vector<std::string>& problems() const { return problems_; }
  std::vector<acq::TakeRow> Takes() const { return catalog_.Takes(); }

  std::filesystem::path TakeDir(const std::string& take_id) const { return dir() / "takes" / take_id; }
  // After session.json was rewritten with new details (acq::UpdateSessionDetails).
  void SetInfo(core::SessionInfo info) { context_.info = std::move(info); }

 private:
  SessionDocument(prep::SessionContext context, acq::Catalog catalog)
      : context_(std::move(context)), catalog_(std::move(catalog)) {}

  prep::SessionContext context_;
  acq::Catalog catalog_;
  std::vector<std::string> problems_;
};

// Throws Error when `json` (read from `file`) carries a "version" newer than `supported`, with a
// message that says which version the file has and that a newer facecap wrote it.
void CheckFormatVersion(const std::string& json_text, const std::filesystem::path& file, int supported);

}  // namespace facecap::viewer

#pragma once
// The session catalog: an SQLite index of a session's takes and their events
// (`<session>/catalog.sqlite`), so the CLI (`facecap takes`) and the studio list, filter and
// annotate takes without opening every take.json. The take folders stay the truth for the data;
// the catalog owns what users decide (status, notes) and can be rebuilt from take.json files.
//
// Concurrency: the database runs in WAL mode with a busy timeout, so several processes (CLI and
// studio) may read and write it at once; a writer waits up to `busy_timeout_ms` for another's
// lock before failing. One Catalog object is one connection: use it from one thread at a time.
// Errors: IoError (cannot open/write: names the database file and SQLite's message, e.g.
// "database is locked"), FormatError (not a facecap catalog / newer schema), OptionsError
// (bad status value, unknown take).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/take_info.h"

struct sqlite3;

namespace facecap::acq {

inline constexpr const char* kCatalogFileName = "catalog.sqlite";

// The status values the catalog accepts, in workflow order.
inline constexpr const char* kTakeStatuses[] = {"recorded", "cleaned", "labelled", "rejected"};
bool IsValidTakeStatus(const std::string& status);

struct TakeRow {
  std::string id;                  // take id = folder name under takes/
  std::string sentence_id;
  std::string prompt_text;
  std::string emotion;
  int take_number = 0;
  double capture_start_s = 0.0;    // start on the tracker's clock (s), as take.json capture_start_s
  double duration_s = 0.0;
  std::int64_t frames = 0;
  std::int64_t dropped_frames = 0; // rows the tracker dropped
  std::string status = "recorded"; // one of kTakeStatuses
  std::string notes;
  bool recovered = false;          // finalised by RecoverSession after an interrupted recording
  bool operator==(const TakeRow&) const = default;
};

struct EventRow {
  std::string take_id;
  double time_s = 0.0;  // from the take's first frame (s); negative before it
  std::string kind;     // e.g. "capture-started", "connection-lost", "note"
  std::string text;
  bool operator==(const EventRow&) const = default;
};

// Sets the columns of `row` that come from the take's record (id, sentence, prompt, emotion,
// take number, capture start, frames, duration, dropped rows, recovered), keeping what users
// decide (status, notes).
void UpdateRowFromTake(const core::TakeInfo& info, TakeRow& row);
// The take's events as catalog rows (a recorded take's; empty for others).
std::vector<EventRow> EventRowsOfTake(const core::TakeInfo& info);


struct CatalogOptions {
  int busy_timeout_ms = 5000;  // how long a statement waits for another connection's lock
};

// A take folder whose take.json cannot be read: listed as such, never silently left out.
struct UnreadableTake {
  std::string id;     // the folder name
  std::string error;  // names the file and the field
};

// The rows the take.json files under <session>/takes/ give (sorted by id), with status and notes
// as the files hold them.
struct TakeFileScan {
  std::vector<TakeRow> rows;
  std::vector<core::TakeInfo> infos;     // parallel to rows
  std::vector<UnreadableTake> unreadable;
  std::vector<std::string> problems;     // values replaced (folder name, status), one line each
};
TakeFileScan ScanTakeFiles(const std::filesystem::path& session_dir);

struct RebuildSummary {
  int added = 0;                      // takes not in the catalog before
  int updated = 0;                    // existing rows refreshed from their take.json
  std::vector<UnreadableTake> unreadable;
  std::vector<std::string> problems;  // take.json files skipped or values replaced, one line each
};

class Catalog {
 public:
  // Opens `<session_dir>/catalog.sqlite`, creating the file and schema when absent (the session
  // folder must exist). Throws IoError, FormatError (not a catalog, or a newer schema version).
  static Catalog Open(const std::filesystem::path& session_dir, const CatalogOptions& options = {});
  // Opens an existing catalog for reading only, e.g. of a session on read-only media or another
  // user's; nothing when the session has no catalog. Its write methods then throw IoError.
  static std::optional<Catalog> OpenReadOnly(const std::filesystem::path& session_dir,
                                             const CatalogOptions& options = {});
  ~Catalog();
  Catalog(Catalog&&) noexcept;
  Catalog& operator=(Catalog&&) noexcept;

  const std::filesystem::path& path() const { return path_; }

  // Inserts or replaces the row with `row.id` (all columns). Throws OptionsError for an invalid
  // status or empty id, IoError for database failures.
  void UpsertTake(const TakeRow& row);
  std::vector<TakeRow> Takes() const;  // sorted by id
  std::optional<TakeRow> FindTake(const std::string& id) const;
  // Throw OptionsError when the take is not in the catalog or the status is not one of kTakeStatuses.
  void SetStatus(const std::string& id, const std::string& status);
  void SetNotes(const std::string& id, const std::string& notes);
  // Throws OptionsError when the take is not in the catalog.
  void AddEvent(const EventRow& event);
  // Replaces every event of `take_id` in one transaction (used when a take is (re)finalised).
  void ReplaceEvents(const std::string& take_id, const std::vector<EventRow>& events);
  std::vector<EventRow> Events(const std::string& take_id) const;  // by time, then insertion

  // Scans `<session>/takes/*/take.json` (e.g. a simulated session, which has no catalog) and
  // upserts one row per file. File-derived columns are refreshed; status and notes of rows that
  // already exist are kept, because the catalog is where users change them. Files that cannot be
  // read or parsed are reported in the summary, not thrown.
  RebuildSummary Rebuild();

  static constexpr int kSchemaVersion = 1;

 private:
  struct Statements;
  Catalog(std::filesystem::path path, sqlite3* db);
  void Exec(const char* sql) const;
  void RequireTake(const std::string& id) const;

  std::filesystem::path path_;
  std::filesystem::path session_dir_;
  sqlite3* db_ = nullptr;
  std::unique_ptr<Statements> statements_;
};

}  // namespace facecap::acq

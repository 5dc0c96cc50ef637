#include "acquisition/catalog/catalog.h"

#include <sqlite3.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <system_error>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/take_info.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS takes (
  id             TEXT PRIMARY KEY NOT NULL,
  sentence_id    TEXT NOT NULL DEFAULT '',
  prompt_text    TEXT NOT NULL DEFAULT '',
  emotion        TEXT NOT NULL DEFAULT '',
  take_number    INTEGER NOT NULL DEFAULT 0,
  capture_start  REAL NOT NULL DEFAULT 0,
  duration_s     REAL NOT NULL DEFAULT 0,
  frames         INTEGER NOT NULL DEFAULT 0,
  dropped_frames INTEGER NOT NULL DEFAULT 0,
  status         TEXT NOT NULL DEFAULT 'recorded'
                 CHECK (status IN ('recorded', 'cleaned', 'labelled', 'rejected')),
  notes          TEXT NOT NULL DEFAULT '',
  recovered      INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE IF NOT EXISTS events (
  take_id TEXT NOT NULL REFERENCES takes(id) ON DELETE CASCADE,
  time_s  REAL NOT NULL,
  kind    TEXT NOT NULL,
  text    TEXT NOT NULL DEFAULT ''
);
CREATE INDEX IF NOT EXISTS events_by_take ON events (take_id, time_s);
)sql";

constexpr const char* kTakeColumns =
    "id, sentence_id, prompt_text, emotion, take_number, capture_start, duration_s, frames, dropped_frames, status, "
    "notes, recovered";

[[noreturn]] void ThrowSqlite(int code, const std::string& message, const fs::path& path, const std::string& what) {
  if ((code & 0xff) == SQLITE_NOTADB || (code & 0xff) == SQLITE_CORRUPT)
    throw FormatError::AtByte(path.string(), 0, fmt::format("an SQLite catalog ({} failed: {})", what, message));
  std::string hint;
  if ((code & 0xff) == SQLITE_BUSY || (code & 0xff) == SQLITE_LOCKED)
    hint = "; another program holds the catalog locked, retry when it is done";
  if ((code & 0xff) == SQLITE_CONSTRAINT) hint = "; the value breaks a rule of the catalog schema";
  throw IoError(fmt::format("catalog {}: {} failed: {}{}", path.string(), what, message, hint));
}

[[noreturn]] void ThrowSqlite(sqlite3* db, const fs::path& path, const std::string& what) {
  ThrowSqlite(db ? sqlite3_extended_errcode(db) : SQLITE_NOMEM, db ? sqlite3_errmsg(db) : "out of memory", path, what);
}

// RAII for one prepared statement; Reset() readies it for the next use with new bindings.
class Statement {
 public:
  Statement(sqlite3* db, const fs::path& path, const char* sql) : db_(db), path_(&path) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) ThrowSqlite(db, path, "preparing a statement");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& Reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
    return *this;
  }
  Statement& Bind(int i, const std::string& v) {
    Check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& Bind(int i, double v) {
    Check(sqlite3_bind_double(stmt_, i, v));
    return *this;
  }
  Statement& Bind(int i, std::int64_t v) {
    Check(sqlite3_bind_int64(stmt_, i, v));
    return *this;
  }
  // True while rows come; false when done. Throws IoError naming `what`.
  bool Step(const char* what) {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    const int code = sqlite3_extended_errcode(db_);
    const std::string message = sqlite3_errmsg(db_);
    sqlite3_reset(stmt_);  // releases the failed statement's locks
    ThrowSqlite(code, message, *path_, what);
  }
  void Run(const char* what) {
    while (Step(what)) {
    }
  }
  std::string Text(int col) const {
    const auto* p = sqlite3_column_text(stmt_, col);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
             : std::string();
  }
  double Double(int col) const { return sqlite3_column_double(stmt_, col); }
  std::int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK) ThrowSqlite(db_, *path_, "binding a value");
  }
  sqlite3* db_;
  const fs::path* path_;
  sqlite3_stmt* stmt_ = nullptr;
};

TakeRow ReadTakeRow(const Statement& s) {
  TakeRow row;
  row.id = s.Text(0);
  row.sentence_id = s.Text(1);
  row.prompt_text = s.Text(2);
  row.emotion = s.Text(3);
  row.take_number = static_cast<int>(s.Int(4));
  row.capture_start_s = s.Double(5);
  row.duration_s = s.Double(6);
  row.frames = s.Int(7);
  row.dropped_frames = s.Int(8);
  row.status = s.Text(9);
  row.notes = s.Text(10);
  row.recovered = s.Int(11) != 0;
  return row;
}

void CheckStatus(const std::string& status) {
  if (!IsValidTakeStatus(status))
    throw OptionsError(fmt::format("take status \"{}\" is not one of recorded, cleaned, labelled, rejected", status));
}

}  // namespace

void UpdateRowFromTake(const core::TakeInfo& info, TakeRow& row) {
  row.id = info.take_id;
  row.sentence_id = info.sentence_id;
  row.prompt_text = info.text;
  row.emotion = info.emotion;
  row.take_number = info.take_number;
  row.capture_start_s = info.capture_start_s.value_or(0.0);
  row.frames = info.frames;
  row.duration_s = info.duration_s();
  // take.json lists the dropped rows (docs/session-layout.md); the recorder adds the count.
  row.dropped_frames = info.recording ? info.recording->dropped_frame_count
                                      : static_cast<std::int64_t>(info.dropped_frames.size());
  row.recovered = info.recording && info.recording->recovered;
}

std::vector<EventRow> EventRowsOfTake(const core::TakeInfo& info) {
  std::vector<EventRow> rows;
  if (info.recording)
    for (const core::TakeEvent& e : info.recording->events) rows.push_back({info.take_id, e.time_s, e.kind, e.text});
  return rows;
}

bool IsValidTakeStatus(const std::string& status) {
  return std::any_of(std::begin(kTakeStatuses), std::end(kTakeStatuses), [&](const char* s) { return status == s; });
}

struct Catalog::Statements {
  Statements(sqlite3* db, const fs::path& path)
      : upsert(db, path,
               "INSERT INTO takes (id, sentence_id, prompt_text, emotion, take_number, capture_start, duration_s, frames, "
               "dropped_frames, status, notes, recovered) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12) "
               "ON CONFLICT(id) DO UPDATE SET sentence_id = ?2, prompt_text = ?3, emotion = ?4, take_number = ?5, "
               "capture_start = ?6, duration_s = ?7, frames = ?8, dropped_frames = ?9, status = ?10, notes = ?11, "
               "recovered = ?12"),
        all(db, path, fmt::format("SELECT {} FROM takes ORDER BY id", kTakeColumns).c_str()),
        find(db, path, fmt::format("SELECT {} FROM takes WHERE id = ?1", kTakeColumns).c_str()),
        set_status(db, path, "UPDATE takes SET status = ?2 WHERE id = ?1"),
        set_notes(db, path, "UPDATE takes SET notes = ?2 WHERE id = ?1"),
        add_event(db, path, "INSERT INTO events (take_id, time_s, kind, text) VALUES (?1, ?2, ?3, ?4)"),
        delete_events(db, path, "DELETE FROM events WHERE take_id = ?1"),
        events(db, path, "SELECT take_id, time_s, kind, text FROM events WHERE take_id = ?1 ORDER BY time_s, rowid") {}
  Statement upsert, all, find, set_status, set_notes, add_event, delete_events, events;
};

// A write transaction taken with BEGIN IMMEDIATE, so two writers queue on the busy timeout instead
// of deadlocking on a read-to-write upgrade; rolled back unless committed.
class CatalogTransaction {
 public:
  CatalogTransaction(sqlite3* db, const fs::path& path) : db_(db), path_(path) {
    if (sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) != SQLITE_OK)
      ThrowSqlite(db_, path_, "starting a transaction");
  }
  ~CatalogTransaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void Commit() {
    if (sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) ThrowSqlite(db_, path_, "committing");
    done_ = true;
  }

 private:
  sqlite3* db_;
  const fs::path& path_;
  bool done_ = false;
};

Catalog::Catalog(fs::path path, sqlite3* db) : path_(std::move(path)), session_dir_(path_.parent_path()), db_(db) {}

Catalog::~Catalog() {
  statements_.reset();  // statements must be finalised before the connection closes
  if (db_) sqlite3_close(db_);
}

Catalog::Catalog(Catalog&& other) noexcept
    : path_(std::move(other.path_)), session_dir_(std::move(other.session_dir_)),
      db_(std::exchange(other.db_, nullptr)), statements_(std::move(other.statements_)) {}

Catalog& Catalog::operator=(Catalog&& other) noexcept {
  if (this != &other) {
    statements_.reset();
    if (db_) sqlite3_close(db_);
    path_ = std::move(other.path_);
    session_dir_ = std::move(other.session_dir_);
    db_ = std::exchange(other.db_, nullptr);
    statements_ = std::move(other.statements_);
  }
  return *this;
}

void Catalog::Exec(const char* sql) const {
  if (sqlite3_exec(db_, sql, nullptr, nullptr, nullptr) != SQLITE_OK)
    ThrowSqlite(db_, path_, fmt::format("running \"{:.48}\"", io::Trim(sql)));
}

Catalog Catalog::Open(const fs::path& session_dir, const CatalogOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(session_dir, ec))
    throw IoError(fmt::format("cannot open the catalog: session folder {} does not exist", session_dir.string()));
  const fs::path path = session_dir / kCatalogFileName;
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  Catalog catalog(path, db);  // owns db from here, even when opening failed
  if (rc != SQLITE_OK) ThrowSqlite(db, path, "opening");
  sqlite3_extended_result_codes(db, 1);
  sqlite3_busy_timeout(db, std::max(0, options.busy_timeout_ms));
  // WAL lets readers and one writer proceed together; FULL sync keeps a commit durable, which
  // costs little here because catalog writes are rare (one per take).
  catalog.Exec("PRAGMA journal_mode = WAL");
  catalog.Exec("PRAGMA synchronous = FULL");
  catalog.Exec("PRAGMA foreign_keys = ON");
  {
    CatalogTransaction transaction(db, catalog.path_);
    catalog.Exec(kSchema);
    Statement version(db, catalog.path_, "SELECT MAX(version) FROM schema_version");
    version.Step("reading the schema version");
    const std::int64_t found = version.Int(0);
    if (found == 0) {
      Statement insert(db, catalog.path_, "INSERT INTO schema_version (version) VALUES (?1)");
      insert.Bind(1, static_cast<std::int64_t>(kSchemaVersion)).Run("writing the schema version");
    } else if (found > kSchemaVersion) {
      throw FormatError::AtByte(path.string(), 0,
                                fmt::format("catalog schema version <= {}, found {}: written by a newer facecap; "
                                            "update facecap",
                                            kSchemaVersion, found));
    }
    transaction.Commit();
  }
  catalog.statements_ = std::make_unique<Statements>(db, catalog.path_);
  return catalog;
}

namespace {

// `file:` URI of a path (RFC 3986 percent-encoding of everything but unreserved characters and /).
std::string FileUri(const fs::path& path, const char* query) {
  std::string uri = "file:";
  for (const unsigned char ch : fs::absolute(path).string()) {
    if (std::isalnum(ch) || std::strchr("-._~/", ch)) uri += static_cast<char>(ch);
    else uri += fmt::format("%{:02X}", ch);
  }
  return uri + "?" + query;
}

}  // namespace

std::optional<Catalog> Catalog::OpenReadOnly(const fs::path& session_dir, const CatalogOptions& options) {
  const fs::path path = session_dir / kCatalogFileName;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  // mode=ro still needs the WAL index (-shm), which a read-only folder cannot create; immutable=1
  // then reads the main file alone (changes still in a -wal file are not seen: a writer
  // checkpoints them when it closes, so a session copied to read-only media has none).
  for (const char* query : {"mode=ro", "immutable=1"}) {
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(FileUri(path, query).c_str(), &db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
    Catalog catalog(path, db);
    if (rc != SQLITE_OK) continue;
    sqlite3_extended_result_codes(db, 1);
    sqlite3_busy_timeout(db, std::max(0, options.busy_timeout_ms));
    if (sqlite3_exec(db, "SELECT MAX(version) FROM schema_version", nullptr, nullptr, nullptr) != SQLITE_OK) {
      if (std::string_view(query) == "immutable=1") ThrowSqlite(db, path, "reading (read-only)");
      continue;
    }
    Statement version(db, catalog.path_, "SELECT MAX(version) FROM schema_version");
    version.Step("reading the schema version");
    if (version.Int(0) > kSchemaVersion)
      throw FormatError::AtByte(path.string(), 0,
                                fmt::format("catalog schema version <= {}, found {}: written by a newer facecap; "
                                            "update facecap",
                                            kSchemaVersion, version.Int(0)));
    catalog.statements_ = std::make_unique<Statements>(db, catalog.path_);
    return catalog;
  }
  throw IoError(fmt::format("cannot open the catalog {} for reading", path.string()));
}

void Catalog::UpsertTake(const TakeRow& row) {
  if (row.id.empty()) throw OptionsError("catalog take row: id must not be empty");
  CheckStatus(row.status);
  statements_->upsert.Reset()
      .Bind(1, row.id)
      .Bind(2, row.sentence_id)
      .Bind(3, row.prompt_text)
      .Bind(4, row.emotion)
      .Bind(5, static_cast<std::int64_t>(row.take_number))
      .Bind(6, row.capture_start_s)
      .Bind(7, row.duration_s)
      .Bind(8, row.frames)
      .Bind(9, row.dropped_frames)
      .Bind(10, row.status)
      .Bind(11, row.notes)
      .Bind(12, static_cast<std::int64_t>(row.recovered ? 1 : 0))
      .Run("storing take");
}

std::vector<TakeRow> Catalog::Takes() const {
  std::vector<TakeRow> rows;
  auto& s = statements_->all.Reset();
  while (s.Step("listing takes")) rows.push_back(ReadTakeRow(s));
  return rows;
}

std::optional<TakeRow> Catalog::FindTake(const std::string& id) const {
  auto& s = statements_->find.Reset().Bind(1, id);
  std::optional<TakeRow> row;
  if (s.Step("finding a take")) row = ReadTakeRow(s);
  s.Reset();  // ends the read so it does not pin an old WAL snapshot
  return row;
}

void Catalog::RequireTake(const std::string& id) const {
  if (!FindTake(id))
    throw OptionsError(fmt::format("take \"{}\" is not in the catalog {}; rebuild the catalog or check the id", id,
                                   path_.string()));
}

void Catalog::SetStatus(const std::string& id, const std::string& status) {
  CheckStatus(status);
  RequireTake(id);
  statements_->set_status.Reset().Bind(1, id).Bind(2, status).Run("setting the status");
}

void Catalog::SetNotes(const std::string& id, const std::string& notes) {
  RequireTake(id);
  statements_->set_notes.Reset().Bind(1, id).Bind(2, notes).Run("setting the notes");
}

void Catalog::AddEvent(const EventRow& event) {
  RequireTake(event.take_id);
  statements_->add_event.Reset()
      .Bind(1, event.take_id)
      .Bind(2, event.time_s)
      .Bind(3, event.kind)
      .Bind(4, event.text)
      .Run("adding an event");
}

void Catalog::ReplaceEvents(const std::string& take_id, const std::vector<EventRow>& events) {
  RequireTake(take_id);
  CatalogTransaction transaction(db_, path_);
  statements_->delete_events.Reset().Bind(1, take_id).Run("removing events");
  for (const auto& e : events)
    statements_->add_event.Reset().Bind(1, take_id).Bind(2, e.time_s).Bind(3, e.kind).Bind(4, e.text).Run("adding an event");
  transaction.Commit();
}

std::vector<EventRow> Catalog::Events(const std::string& take_id) const {
  std::vector<EventRow> rows;
  auto& s = statements_->events.Reset().Bind(1, take_id);
  while (s.Step("listing events")) rows.push_back({s.Text(0), s.Double(1), s.Text(2), s.Text(3)});
  return rows;
}

TakeFileScan ScanTakeFiles(const fs::path& session_dir) {
  TakeFileScan scan;
  const fs::path takes_dir = session_dir / "takes";
  std::error_code ec;
  if (!fs::is_directory(takes_dir, ec)) return scan;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(takes_dir, ec))
    if (entry.is_directory(ec) && fs::exists(entry.path() / "take.json", ec)) files.push_back(entry.path() / "take.json");
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    const std::string folder = file.parent_path().filename().string();
    core::TakeInfo info;
    try {
      info = core::TakeInfo::Load(file);
    } catch (const Error& e) {
      scan.unreadable.push_back({folder, e.what()});
      continue;
    }
    if (info.take_id != folder) {
      scan.problems.push_back(
          fmt::format("{}: take_id \"{}\" differs from its folder; the folder name is used", file.string(), info.take_id));
      info.take_id = folder;
    }
    TakeRow row;
    UpdateRowFromTake(info, row);
    row.status = info.status;
    if (!IsValidTakeStatus(row.status)) {
      scan.problems.push_back(
          fmt::format("{}: status \"{}\" is not a catalog status; stored as \"recorded\"", file.string(), row.status));
      row.status = "recorded";
    }
    row.notes = info.notes;
    scan.rows.push_back(std::move(row));
    scan.infos.push_back(std::move(info));
  }
  return scan;
}

RebuildSummary Catalog::Rebuild() {
  TakeFileScan scan = ScanTakeFiles(session_dir_);
  RebuildSummary summary;
  summary.unreadable = scan.unreadable;
  summary.problems = scan.problems;
  for (const auto& bad : scan.unreadable)
    summary.problems.push_back(fmt::format("skipped, cannot read take.json: {}", bad.error));
  CatalogTransaction transaction(db_, path_);
  for (std::size_t i = 0; i < scan.rows.size(); ++i) {
    TakeRow& row = scan.rows[i];
    const core::TakeInfo& info = scan.infos[i];
    if (const auto existing = FindTake(row.id)) {
      // The catalog is where users change status and notes.
      row.status = existing->status;
      row.notes = existing->notes;
      ++summary.updated;
    } else {
      ++summary.added;
    }
    UpsertTake(row);
    if (info.recording) {
      statements_->delete_events.Reset().Bind(1, row.id).Run("removing events");
      for (const auto& e : EventRowsOfTake(info))
        statements_->add_event.Reset().Bind(1, row.id).Bind(2, e.time_s).Bind(3, e.kind).Bind(4, e.text).Run("adding an event");
    }
  }
  transaction.Commit();
  return summary;
}

}  // namespace facecap::acq

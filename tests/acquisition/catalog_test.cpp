// The SQLite session catalog: rows, status and notes, events, concurrent connections (WAL),
// rebuild from take.json files, and the errors a user sees.
#include <sqlite3.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <random>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "acquisition/catalog/catalog.h"
#include "acquisition/catalog/session_folder.h"
#include "core/error.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;

TakeRow Row(const std::string& id, std::mt19937_64& rng) {
  TakeRow row;
  row.id = id;
  row.sentence_id = "s" + id.substr(0, 3);
  row.prompt_text = "Det är en fin dag — " + id;
  row.emotion = "happy";
  row.take_number = static_cast<int>(rng() % 5) + 1;
  row.capture_start_s = static_cast<double>(rng() % 100000) / 8.0;
  row.duration_s = static_cast<double>(rng() % 1000) / 4.0;
  row.frames = static_cast<std::int64_t>(rng() % 100000);
  row.dropped_frames = static_cast<std::int64_t>(rng() % 10);
  return row;
}

std::string ErrorText(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(CatalogTest, OpenCreatesTheDatabaseInWalMode) {
  test::TempDir session;
  {
    Catalog catalog = Catalog::Open(session.path());
    EXPECT_TRUE(catalog.Takes().empty());
    EXPECT_EQ(catalog.path(), session / kCatalogFileName);
  }
  EXPECT_TRUE(fs::exists(session / kCatalogFileName));
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((session / kCatalogFileName).c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)), "wal");
  sqlite3_finalize(stmt);
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT version FROM schema_version", -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(stmt, 0), Catalog::kSchemaVersion);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  // Opening again keeps the one schema row.
  EXPECT_NO_THROW(Catalog::Open(session.path()));
  EXPECT_THROW(Catalog::Open(session / "missing"), IoError);
}

TEST(CatalogTest, UpsertListFindStatusNotes) {
  test::TempDir session;
  auto rng = test::Rng(1);
  Catalog catalog = Catalog::Open(session.path());
  const TakeRow b = Row("s002-sad-1", rng), a = Row("s001-happy-2", rng), c = Row("s003-angry-1", rng);
  catalog.UpsertTake(b);
  catalog.UpsertTake(a);
  catalog.UpsertTake(c);
  const auto rows = catalog.Takes();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], a);
  EXPECT_EQ(rows[1], b);
  EXPECT_EQ(rows[2], c);
  EXPECT_EQ(catalog.FindTake("s002-sad-1"), b);
  EXPECT_FALSE(catalog.FindTake("nope"));

  TakeRow changed = b;
  changed.frames = 42;
  changed.recovered = true;
  catalog.UpsertTake(changed);
  EXPECT_EQ(catalog.FindTake(b.id), changed);
  EXPECT_EQ(catalog.Takes().size(), 3u);

  catalog.SetStatus(b.id, "cleaned");
  catalog.SetNotes(b.id, "blink at 1.2 s");
  EXPECT_EQ(catalog.FindTake(b.id)->status, "cleaned");
  EXPECT_EQ(catalog.FindTake(b.id)->notes, "blink at 1.2 s");

  const std::string bad = ErrorText([&] { catalog.SetStatus(b.id, "accepted"); });
  EXPECT_NE(bad.find("\"accepted\" is not one of recorded, cleaned, labelled, rejected"), std::string::npos) << bad;
  EXPECT_THROW(catalog.SetStatus("nope", "rejected"), OptionsError);
  EXPECT_THROW(catalog.SetNotes("nope", "x"), OptionsError);
  TakeRow bad_row = a;
  bad_row.status = "done";
  EXPECT_THROW(catalog.UpsertTake(bad_row), OptionsError);
  EXPECT_EQ(catalog.FindTake(b.id)->status, "cleaned");
}

TEST(CatalogTest, TheStatusCheckConstraintGuardsOtherWriters) {
  test::TempDir session;
  auto rng = test::Rng(2);
  Catalog::Open(session.path()).UpsertTake(Row("t1", rng));
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((session / kCatalogFileName).c_str(), &db), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(db, "UPDATE takes SET status = 'bogus' WHERE id = 't1'", nullptr, nullptr, nullptr),
            SQLITE_CONSTRAINT);
  EXPECT_NE(std::string(sqlite3_errmsg(db)).find("CHECK constraint failed"), std::string::npos) << sqlite3_errmsg(db);
  sqlite3_close(db);
  EXPECT_EQ(Catalog::Open(session.path()).FindTake("t1")->status, "recorded");
}

TEST(CatalogTest, EventsAreListedByTimeAndReplaced) {
  test::TempDir session;
  auto rng = test::Rng(3);
  Catalog catalog = Catalog::Open(session.path());
  catalog.UpsertTake(Row("t1", rng));
  catalog.UpsertTake(Row("t2", rng));
  catalog.AddEvent({"t1", 2.5, "note", "cough"});
  catalog.AddEvent({"t1", -0.5, "capture-started", ""});
  catalog.AddEvent({"t2", 1.0, "connection-lost", "cable"});
  const auto events = catalog.Events("t1");
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0], (EventRow{"t1", -0.5, "capture-started", ""}));
  EXPECT_EQ(events[1], (EventRow{"t1", 2.5, "note", "cough"}));
  catalog.ReplaceEvents("t1", {{"t1", 0.25, "reconnected", "ok"}});
  ASSERT_EQ(catalog.Events("t1").size(), 1u);
  EXPECT_EQ(catalog.Events("t1")[0].kind, "reconnected");
  EXPECT_EQ(catalog.Events("t2").size(), 1u);
  EXPECT_THROW(catalog.AddEvent({"ghost", 0.0, "note", ""}), OptionsError);
}

TEST(CatalogTest, TwoConnectionsReadAndWriteConcurrently) {
  test::TempDir session;
  Catalog first = Catalog::Open(session.path());
  Catalog second = Catalog::Open(session.path());
  std::atomic<int> failures{0};
  const auto writer = [&](Catalog& catalog, const std::string& prefix, std::uint64_t salt) {
    auto rng = test::Rng(salt);
    for (int i = 0; i < 100; ++i) {
      try {
        catalog.UpsertTake(Row(prefix + std::to_string(1000 + i), rng));
        if (catalog.Takes().empty()) ++failures;
      } catch (const Error&) {
        ++failures;
      }
    }
  };
  std::thread a([&] { writer(first, "a", 10); });
  std::thread b([&] { writer(second, "b", 11); });
  a.join();
  b.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(first.Takes().size(), 200u);
  EXPECT_EQ(second.Takes().size(), 200u);
}

TEST(CatalogTest, ReadersProceedDuringAWriteAndABlockedWriterSaysWhy) {
  test::TempDir session;
  auto rng = test::Rng(4);
  CatalogOptions options;
  options.busy_timeout_ms = 100;
  Catalog catalog = Catalog::Open(session.path(), options);
  catalog.UpsertTake(Row("t1", rng));
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open((session / kCatalogFileName).c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE; UPDATE takes SET notes = 'x' WHERE id = 't1'", nullptr, nullptr, nullptr),
            SQLITE_OK);
  // WAL: the reader sees the last committed state while the other connection writes.
  EXPECT_EQ(catalog.FindTake("t1")->notes, "");
  const std::string blocked = ErrorText([&] { catalog.UpsertTake(Row("t2", rng)); });
  EXPECT_NE(blocked.find(kCatalogFileName), std::string::npos) << blocked;
  EXPECT_NE(blocked.find("locked"), std::string::npos) << blocked;
  ASSERT_EQ(sqlite3_exec(other, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);
  EXPECT_EQ(catalog.FindTake("t1")->notes, "x");
  EXPECT_NO_THROW(catalog.UpsertTake(Row("t2", rng)));
}

TEST(CatalogTest, RebuildFromTakeJsonFiles) {
  test::TempDir session;
  for (const char* take : {"s001-happy-1", "s002-sad-2", "broken", "no-json"}) fs::create_directories(session / "takes" / take);
  // As the simulator writes them: dropped_frames is the list of dropped rows.
  test::WriteText(session / "takes/s001-happy-1/take.json",
                  R"({"format":"facecap-take","version":1,"take_id":"s001-happy-1","sentence_id":"s001",
                      "text":"Hej","emotion":"happy","take_number":1,"rate_hz":60.0,"frames":120,"first_frame":1,
                      "capture_start_s":12.5,"dropped_frames":[3,4,9],"status":"recorded","history":[]})");
  test::WriteText(session / "takes/s002-sad-2/take.json",
                  R"({"take_id":"s002-sad-2","sentence_id":"s002","emotion":"sad","take_number":2,"rate_hz":100,
                      "frames":50,"dropped_frame_count":1,"status":"accepted","recovered":true,
                      "events":[{"time_s":0.5,"kind":"note","text":"yawn"}]})");
  test::WriteText(session / "takes/broken/take.json", "{not json");

  Catalog catalog = Catalog::Open(session.path());
  const RebuildSummary summary = catalog.Rebuild();
  EXPECT_EQ(summary.added, 2);
  EXPECT_EQ(summary.updated, 0);
  ASSERT_EQ(summary.problems.size(), 2u);  // the broken file, the unknown status
  const auto rows = catalog.Takes();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].id, "s001-happy-1");
  EXPECT_EQ(rows[0].prompt_text, "Hej");
  EXPECT_EQ(rows[0].frames, 120);
  EXPECT_EQ(rows[0].dropped_frames, 3);
  EXPECT_DOUBLE_EQ(rows[0].duration_s, 2.0);
  EXPECT_DOUBLE_EQ(rows[0].capture_start_s, 12.5);
  EXPECT_EQ(rows[1].status, "recorded");
  EXPECT_EQ(rows[1].dropped_frames, 1);
  EXPECT_TRUE(rows[1].recovered);
  ASSERT_EQ(catalog.Events("s002-sad-2").size(), 1u);
  EXPECT_EQ(catalog.Events("s002-sad-2")[0].text, "yawn");

  // A user's decisions survive a rebuild; file facts are refreshed.
  catalog.SetStatus("s001-happy-1", "labelled");
  catalog.SetNotes("s001-happy-1", "good");
  const RebuildSummary again = catalog.Rebuild();
  EXPECT_EQ(again.added, 0);
  EXPECT_EQ(again.updated, 2);
  EXPECT_EQ(catalog.FindTake("s001-happy-1")->status, "labelled");
  EXPECT_EQ(catalog.FindTake("s001-happy-1")->notes, "good");
  EXPECT_EQ(catalog.Events("s002-sad-2").size(), 1u);
}

TEST(CatalogTest, NotACatalogOrANewerSchemaIsAFormatError) {
  test::TempDir session;
  test::WriteText(session / kCatalogFileName, std::string(4096, 'x'));
  const std::string text = ErrorText([&] { Catalog::Open(session.path()); });
  EXPECT_NE(text.find(kCatalogFileName), std::string::npos) << text;
  EXPECT_THROW(Catalog::Open(session.path()), FormatError);

  test::TempDir newer;
  Catalog::Open(newer.path());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((newer / kCatalogFileName).c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE schema_version SET version = 99", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  const std::string newer_text = ErrorText([&] { Catalog::Open(newer.path()); });
  EXPECT_NE(newer_text.find("newer facecap"), std::string::npos) << newer_text;
}

TEST(SessionDetailsTest, NewDetailsAreWrittenAndEverythingElseIsKept) {
  test::TempDir dir;
  const fs::path session = dir.path() / "anna";
  core::SessionInfo created = DefaultSessionInfo(session);
  created.emotions = {"neutral", "happy"};
  created.marker_layout = "paper29";
  created.prompts = "prompts.tsv";
  created.extra["studio_layout"] = "wide";
  CreateSession(session, created);
  auto rng = test::Rng(7);
  Catalog::Open(session).UpsertTake(Row("s001-happy-1", rng));

  SessionDetails details = DetailsOf(core::SessionInfo::Load(session / "session.json"));
  EXPECT_EQ(details.emotions, (std::vector<std::string>{"neutral", "happy"}));
  details.name = "Anna, day 1";
  details.actor = "anna";
  details.date = "2026-03-14";
  details.tracker = "Qualisys QTM 2023.1";
  details.notes = "two markers re-glued after take 12\nlight from the left";
  details.emotions = {"neutral", "happy", "sad"};
  const core::SessionInfo updated = UpdateSessionDetails(session, details);
  const core::SessionInfo read = core::SessionInfo::Load(session / "session.json");
  for (const core::SessionInfo* info : {&updated, &read}) {
    EXPECT_EQ(info->name, "Anna, day 1");
    EXPECT_EQ(info->actor, "anna");
    EXPECT_EQ(info->date, "2026-03-14");
    EXPECT_EQ(info->tracker, "Qualisys QTM 2023.1");
    EXPECT_EQ(info->notes, details.notes);
    EXPECT_EQ(info->emotions, details.emotions);
    // What the takes were recorded with is untouched.
    EXPECT_EQ(info->marker_layout, "paper29");
    EXPECT_EQ(info->prompts, "prompts.tsv");
    EXPECT_EQ(info->marker_rate_hz, created.marker_rate_hz);
    EXPECT_EQ(info->sync_channel, created.sync_channel);
    ASSERT_EQ(info->extra.count("studio_layout"), 1u);
    EXPECT_EQ(info->extra.at("studio_layout"), created.extra["studio_layout"]);
  }
}

TEST(SessionDetailsTest, RefusalsNameTheProblemAndWriteNothing) {
  test::TempDir dir;
  const fs::path session = dir.path() / "s";
  core::SessionInfo created = DefaultSessionInfo(session);
  created.emotions = {"neutral", "happy"};
  CreateSession(session, created);
  auto rng = test::Rng(7);
  Catalog catalog = Catalog::Open(session);
  catalog.UpsertTake(Row("s001-happy-1", rng));
  catalog.UpsertTake(Row("s002-happy-1", rng));
  auto file_text = [&] {
    std::ifstream in(session / "session.json", std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  };
  const std::string before = file_text();
  const SessionDetails original = DetailsOf(created);

  SessionDetails drop_happy = original;
  drop_happy.emotions = {"neutral"};
  const std::string dropped = ErrorText([&] { UpdateSessionDetails(session, drop_happy); });
  EXPECT_NE(dropped.find("cannot drop emotion 'happy'"), std::string::npos) << dropped;
  EXPECT_NE(dropped.find("2 takes"), std::string::npos) << dropped;
  EXPECT_NE(dropped.find("s001-happy-1"), std::string::npos) << dropped;
  // An emotion without takes may go.
  SessionDetails drop_neutral = original;
  drop_neutral.emotions = {"happy"};
  SessionDetails unknown = original;
  unknown.emotions = {"happy", "bored"};
  const std::string unknown_error = ErrorText([&] { UpdateSessionDetails(session, unknown); });
  EXPECT_NE(unknown_error.find("'bored' is not one of neutral"), std::string::npos) << unknown_error;
  SessionDetails unnamed = original;
  unnamed.name = "";
  EXPECT_NE(ErrorText([&] { UpdateSessionDetails(session, unnamed); }).find("session name"), std::string::npos);
  SessionDetails none = original;
  none.emotions.clear();
  EXPECT_NE(ErrorText([&] { UpdateSessionDetails(session, none); }).find("at least one"), std::string::npos);
  EXPECT_EQ(file_text(), before);
  const std::string missing = ErrorText([&] { UpdateSessionDetails(dir.path() / "nowhere", original); });
  EXPECT_NE(missing.find("has no session.json"), std::string::npos) << missing;
  EXPECT_FALSE(fs::exists(dir.path() / "nowhere"));

  EXPECT_EQ(UpdateSessionDetails(session, drop_neutral).emotions, (std::vector<std::string>{"happy"}));
  EXPECT_NE(file_text(), before);
}

}  // namespace
}  // namespace facecap::acq

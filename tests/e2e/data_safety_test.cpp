// Data safety through the real `facecap` binary: the one overwrite rule of every command
// (docs/data-safety.md) — outputs never on an input or on a session's recorded data, an existing
// output replaced only with --force — and the errors a person can act on: usage errors exit 1, a
// read-only session is listed, an unreadable take.json is reported and the other takes go on,
// numeric options out of range are refused by name before anything is written.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/e2e/e2e_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

// A simulated one-sentence session and a few files to aim outputs at; the whole suite shares it.
class DataSafety : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new TempDir();
    const BoundedRun sim = RunFacecap({"simulate", "--out", Session().string(), "--sentences", "2", "--emotions", "happy",
                                    "--seed", "3", "--quiet"});
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
  }
  static void TearDownTestSuite() { delete root_; }
  static fs::path Session() { return root_->path() / "session"; }
  static fs::path Markers() { return Session() / "takes" / "s001-happy-1" / "markers.c3d"; }

  // Runs a command that must be refused: exit 1, `expected` in its message, nothing else changed.
  static void ExpectRefused(const std::vector<std::string>& args, const std::string& expected) {
    const BoundedRun run = RunFacecap(args);
    EXPECT_EQ(run.exit_code, 1) << run.output;
    EXPECT_EQ(run.signal, 0);
    EXPECT_NE(run.output.find(expected), std::string::npos) << "expected \"" << expected << "\" in: " << run.output;
  }

  static TempDir* root_;
  TempDir dir_;
};
TempDir* DataSafety::root_ = nullptr;

TEST_F(DataSafety, AnExistingOutputFileIsReplacedOnlyWithForce) {
  const fs::path out = dir_ / "take.trc";
  WriteText(out, "the user's own file\n");
  ExpectRefused({"convert", Markers().string(), out.string()}, "already exists; pass --force");
  EXPECT_EQ(ReadText(out), "the user's own file\n");
  const BoundedRun forced = RunFacecap({"convert", Markers().string(), out.string(), "--force"});
  ASSERT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_NE(ReadText(out).find("PathFileType"), std::string::npos);  // a TRC now

  // The same rule for every command that writes: each stops before any work.
  const fs::path models = dir_ / "models";
  fs::create_directories(models);
  WriteText(models / "keep.txt", "x");
  ExpectRefused({"train", Markers().string(), "--out", models.string()}, "already exists and is not empty");
  ExpectRefused({"eval", "--models", models.string(), "--corpus", Markers().string(), "--report", models.string()},
                "already exists and is not empty");
  ExpectRefused({"synth", "--model", Markers().string(), "--text", "hej", "--out", out.string()},
                "already exists; pass --force");
  ExpectRefused({"prep", Session().string(), "--truth-labels", "--report", out.string(), "--quiet"},
                "already exists; pass --force");
  ExpectRefused({"prep", Session().string(), "--truth-labels", "--out", out.string(), "--quiet"},
                "already exists; pass --force");
  ExpectRefused({"export", Session().string(), "--format", "h5", "--out", out.string(), "--quiet"},
                "already exists; pass --force");
  ExpectRefused({"export", Session().string(), "--format", "aligner", "--out", models.string(), "--quiet"},
                "already exists and is not empty");
  fs::create_directories(models / "csv");  // export --format csv writes OUT/csv/
  WriteText(models / "csv" / "keep.csv", "x");
  ExpectRefused({"export", Session().string(), "--format", "csv", "--out", models.string(), "--quiet"},
                "already exists and is not empty");
  EXPECT_EQ(ReadText(models / "csv" / "keep.csv"), "x");
  EXPECT_EQ(ReadText(models / "keep.txt"), "x");
}

TEST_F(DataSafety, OutputsNeverLandOnInputsOrSessionDataEvenWithForce) {
  const std::string before = ReadText(Markers());
  const std::string session_json = ReadText(Session() / "session.json");
  ExpectRefused({"convert", Markers().string(), Markers().string(), "--force"}, "is also an input");
  ExpectRefused({"prep", Session().string(), "--truth-labels", "--out", Markers().string(), "--force", "--quiet"},
                "recorded data of session");
  ExpectRefused({"prep", Session().string(), "--truth-labels", "--report", (Session() / "session.json").string(),
                 "--force", "--quiet"},
                "(session.json)");
  ExpectRefused({"convert", Markers().string(), (Session() / "takes" / "new.trc").string(), "--force"}, "(takes/)");
  ExpectRefused({"export", Session().string(), "--format", "aligner", "--out", (Session() / "labels").string(),
                 "--force", "--quiet"},
                "(labels/)");
  ExpectRefused({"synth", "--model", Markers().string(), "--text", "hej", "--out",
                 (Session() / "audio" / "x.fap").string(), "--force"},
                "(audio/)");
  ExpectRefused({"train", Markers().string(), "--out", Session().string(), "--force"}, "an input of this command");
  ExpectRefused({"train", Markers().string(), "--out", (Session() / "truth").string(), "--force"}, "(truth/)");
  EXPECT_EQ(ReadText(Markers()), before);
  EXPECT_EQ(ReadText(Session() / "session.json"), session_json);
}

TEST_F(DataSafety, SimulateNeverWritesIntoARecordedSessionAndReplacesOnlyItsOwn) {
  // A recorded session: the simulated one's files with a real tracker named in session.json.
  const fs::path recorded = dir_ / "recorded";
  fs::copy(Session(), recorded, fs::copy_options::recursive);
  nlohmann::json info = nlohmann::json::parse(ReadText(recorded / "session.json"));
  info["tracker"] = "Qualisys QTM 2023.1";
  WriteText(recorded / "session.json", info.dump(2));
  const std::string recorded_json = ReadText(recorded / "session.json");
  ExpectRefused({"simulate", "--out", recorded.string(), "--sentences", "1", "--seed", "9", "--force", "--quiet"},
                "is a recorded session");
  EXPECT_EQ(ReadText(recorded / "session.json"), recorded_json);
  EXPECT_EQ(ReadText(recorded / "takes" / "s002-happy-1" / "markers.c3d"),
            ReadText(Session() / "takes" / "s002-happy-1" / "markers.c3d"));

  // An earlier simulated session: refused without --force; replaced whole with it, so no take of
  // the old one (s002) mixes into the new one-sentence session.
  const fs::path simulated = dir_ / "simulated";
  fs::copy(Session(), simulated, fs::copy_options::recursive);
  ExpectRefused({"simulate", "--out", simulated.string(), "--sentences", "1", "--emotions", "happy", "--quiet"},
                "already holds a simulated session; pass --force");
  const BoundedRun forced = RunFacecap(
      {"simulate", "--out", simulated.string(), "--sentences", "1", "--emotions", "happy", "--force", "--quiet"});
  ASSERT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_TRUE(fs::exists(simulated / "takes" / "s001-happy-1" / "take.json"));
  EXPECT_FALSE(fs::exists(simulated / "takes" / "s002-happy-1"));
  EXPECT_FALSE(fs::exists(simulated / "truth" / "s002-happy-1"));

  // A file, or a folder inside a session's takes, is no place for a session.
  WriteText(dir_ / "file", "x");
  ExpectRefused({"simulate", "--out", (dir_ / "file").string(), "--quiet"}, "is a file; expected a folder");
  ExpectRefused({"simulate", "--out", (Session() / "takes" / "inner").string(), "--force", "--quiet"}, "(takes/)");
  EXPECT_FALSE(fs::exists(Session() / "takes" / "inner"));
}

TEST_F(DataSafety, TheDemoReplacesOnlyItsOwnEarlierFolder) {
  const fs::path folder = dir_ / "mine";
  fs::create_directories(folder / "session");
  WriteText(folder / "session" / "notes.txt", "a user's notes");
  ExpectRefused({"demo", "--out", folder.string()}, "not an earlier demo's folder");
  EXPECT_EQ(ReadText(folder / "session" / "notes.txt"), "a user's notes");
}

// A killed prep leaves its corpus temporary behind; the next export of that corpus removes it (a
// pid above the kernel's pid_max is never a live process), and leaves a live process's alone.
TEST_F(DataSafety, AStaleCorpusTemporaryIsRemovedByTheNextExport) {
  const fs::path corpus = dir_ / "corpus.h5";
  const fs::path stale = dir_ / "corpus.h5.tmp-4194305-7";
  const fs::path live = dir_ / ("corpus.h5.tmp-" + std::to_string(getpid()) + "-3");
  WriteText(stale, "half a corpus");
  WriteText(live, "another writer's corpus");
  const BoundedRun prep = RunFacecap({"prep", Session().string(), "--truth-labels", "--test-sentences", "1", "--out",
                                   corpus.string(), "--quiet"});
  ASSERT_EQ(prep.exit_code, 0) << prep.output;
  EXPECT_TRUE(fs::exists(corpus));
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
}

TEST_F(DataSafety, UsageErrorsExitOneAndHelpExitsZero) {
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"convert"}, {"--no-such-flag"}, {"info", (dir_ / "missing.c3d").string()}, {"simulate", "--rate", "x"}}) {
    const BoundedRun run = RunFacecap(args);
    EXPECT_EQ(run.exit_code, 1) << args.front() << ": " << run.output;
  }
  EXPECT_EQ(RunFacecap({"prep", "--help"}).exit_code, 0);
  EXPECT_EQ(RunFacecap({"--version"}).exit_code, 0);
}

TEST_F(DataSafety, NumericOptionsOutOfRangeAreRefusedByName) {
  ExpectRefused({"simulate", "--out", (dir_ / "x").string(), "--rate", "nan", "--quiet"}, "rate_hz");
  ExpectRefused({"simulate", "--out", (dir_ / "x").string(), "--rate", "1e300", "--quiet"}, "rate_hz");
  EXPECT_FALSE(fs::exists(dir_ / "x"));
  const fs::path new_session = dir_ / "never-created";
  ExpectRefused({"record", "--source", "replay://" + Markers().string(), "--session", new_session.string(), "--emotion",
                 "happy", "--duration", "nan"},
                "--duration");
  ExpectRefused({"record", "--source", "replay://" + Markers().string(), "--session", new_session.string(), "--emotion",
                 "happy", "--duration", "1e300"},
                "--duration");
  EXPECT_FALSE(fs::exists(new_session));
}

// `facecap takes` on a session nobody may write (read-only media): it lists, and changes nothing.
TEST_F(DataSafety, TakesListsAReadOnlySession) {
  const fs::path session = dir_ / "readonly";
  fs::copy(Session(), session, fs::copy_options::recursive);
  ASSERT_EQ(RunFacecap({"takes", session.string()}).exit_code, 0);  // writes the catalog (WAL)
  const std::string catalog = ReadText(session / "catalog.sqlite");
  // Read-only for everyone; as root, the listing runs as nobody (root ignores permissions).
  ASSERT_EQ(std::system(("chmod -R a-w,a+rX " + Quote(session) + " && chmod a+rx " + Quote(dir_.path())).c_str()), 0);
  std::vector<std::string> args = {FACECAP_CLI, "takes", session.string(), "--json"};
  if (geteuid() == 0) args.insert(args.begin(), {"/usr/bin/setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"});
  const BoundedRun run = RunBounded(args, 2048);
  std::system(("chmod -R u+w " + Quote(session)).c_str());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("\"id\": \"s001-happy-1\""), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("\"id\": \"s002-happy-1\""), std::string::npos) << run.output;
  EXPECT_EQ(ReadText(session / "catalog.sqlite"), catalog);
}

// A take.json that is truncated, an array or has a wrongly typed field: named in `takes` and in
// prep's report, and prep goes on with the other take.
TEST_F(DataSafety, AnUnreadableTakeJsonIsReportedAndTheOtherTakesGoOn) {
  for (const std::string broken : {R"({"take_id": "s002-happy-1", "rate_hz": 6)", R"([1, 2, 3])", "wrong type"}) {
    SCOPED_TRACE(broken);
    const TempDir dir;
    const fs::path session = dir / "session";
    fs::copy(Session(), session, fs::copy_options::recursive);
    const fs::path take_json = session / "takes" / "s002-happy-1" / "take.json";
    if (broken == "wrong type") {
      nlohmann::json take = nlohmann::json::parse(ReadText(take_json));
      take["frames"] = "many";
      WriteText(take_json, take.dump(2));
    } else {
      WriteText(take_json, broken);
    }
    const BoundedRun takes = RunFacecap({"takes", session.string()});
    EXPECT_EQ(takes.exit_code, 0) << takes.output;
    EXPECT_NE(takes.output.find("s002-happy-1"), std::string::npos) << takes.output;
    EXPECT_NE(takes.output.find("unreadable"), std::string::npos) << takes.output;
    EXPECT_NE(takes.output.find(take_json.string()), std::string::npos) << takes.output;

    const fs::path report = dir / "report.json";
    const BoundedRun prep = RunFacecap({"prep", session.string(), "--truth-labels", "--test-sentences", "0", "--report",
                                     report.string(), "--quiet"});
    EXPECT_EQ(prep.exit_code, 0) << prep.output;
    EXPECT_EQ(prep.output.find("internal error"), std::string::npos) << prep.output;
    const nlohmann::json json = nlohmann::json::parse(ReadText(report));
    int ok = 0, failed = 0;
    for (const auto& take : json.at("takes")) {
      if (take.at("ok").get<bool>()) {
        ++ok;
      } else {
        ++failed;
        EXPECT_EQ(take.at("id"), "s002-happy-1");
        EXPECT_NE(take.at("error").get<std::string>().find("take.json"), std::string::npos) << take.dump();
      }
    }
    EXPECT_EQ(ok, 1);
    EXPECT_EQ(failed, 1);
    if (broken == "wrong type") {
      EXPECT_NE(prep.output.find("\"frames\""), std::string::npos) << prep.output;
    }
  }
}

}  // namespace
}  // namespace facecap::test

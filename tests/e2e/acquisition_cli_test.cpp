// Acquisition end to end over real loopback sockets, with real processes: `facecap tracker-sim`
// serving a simulated session, `facecap record --source qtm://…` recording it into a session, the
// catalog listing the takes, the recorded markers equal to the served ones bit for bit; and a
// tracker that drops its connection mid-take.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <regex>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/io/c3d.h"
#include "core/session.h"
#include "sim/simulator.h"
#include "tests/e2e/e2e_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

sim::SimulationOptions Session(const fs::path& out, int sentences) {
  sim::SimulationOptions options;
  options.out_dir = out;
  options.sentences = sentences;
  options.emotions = {core::Emotion::kAngry};
  options.seed = Seed();
  return options;
}

TEST(AcquisitionCli, TrackerSimToRecordIsBitExact) {
  TempDir dir;
  sim::Simulate(Session(dir / "sim", 2));
  TrackerProcess tracker(FACECAP_CLI, "--wait-for-start --session " + Quote(dir / "sim"), dir / "tracker.log");
  ASSERT_GT(tracker.port(), 0) << ReadText(dir / "tracker.log");
  const auto [status, out] = RunCommand(std::string("'") + FACECAP_CLI + "' record --quiet --drive --takes 2 --emotion angry --prompts " +
                                 Quote(dir / "sim" / "prompts.tsv") + " --session " + Quote(dir / "rec") +
                                 " --source qtm://127.0.0.1:" + std::to_string(tracker.port()));
  ASSERT_EQ(status, 0) << out;
  for (const char* id : {"s001-angry-1", "s002-angry-1"}) {
    const core::Take served = io::ReadC3d(dir / "sim" / "takes" / id / "markers.c3d");
    const core::Take recorded = io::ReadC3d(dir / "rec" / "takes" / id / "markers.c3d");
    EXPECT_TRUE(SamePositions(served, recorded)) << id;
    EXPECT_EQ(recorded.first_frame, served.first_frame) << id;
    const auto take = nlohmann::json::parse(ReadText(dir / "rec" / "takes" / id / "take.json"));
    EXPECT_EQ(take["emotion"], "angry");
    EXPECT_EQ(take["frames"].get<std::int64_t>(), served.frame_count());
  }
  const auto [list_status, list] = RunCommand(std::string("'") + FACECAP_CLI + "' takes --json " + Quote(dir / "rec"));
  ASSERT_EQ(list_status, 0) << list;
  const auto rows = nlohmann::json::parse(list);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["id"], "s001-angry-1");
  EXPECT_EQ(rows[0]["status"], "recorded");
  EXPECT_EQ(rows[0]["dropped_frames"], 0);
  // The new folder became a whole session (session.json), so the studio and prep open it.
  const core::SessionInfo info = core::SessionInfo::Load(dir / "rec" / "session.json");
  EXPECT_EQ(info.name, "rec");
  EXPECT_NE(out.find("created session"), std::string::npos) << out;
}

TEST(AcquisitionCli, DisconnectMidTakeLeavesAGapAndRecordingResumes) {
  TempDir dir;
  sim::Simulate(Session(dir / "sim", 1));
  TrackerProcess tracker(FACECAP_CLI, "--loop --fault disconnect-after:1 --session " + Quote(dir / "sim"), dir / "tracker.log");
  ASSERT_GT(tracker.port(), 0) << ReadText(dir / "tracker.log");
  const auto [status, out] = RunCommand(std::string("'") + FACECAP_CLI + "' record --quiet --takes 1 --duration 2.5 --emotion angry " +
                                 "--session " + Quote(dir / "rec") + " --source qtm://127.0.0.1:" + std::to_string(tracker.port()));
  ASSERT_EQ(status, 0) << out;
  const auto take = nlohmann::json::parse(ReadText(dir / "rec" / "takes" / "take-angry-1" / "take.json"));
  // The connection dropped after 1 s; the client reconnected and the take went on, with the lost
  // frames as missing rows.
  // Judged by what was recorded, not by how many frames arrived in 2.5 s of a busy machine: the
  // dropped rows are rows with every marker missing, and measured frames stand on both sides.
  const std::vector<std::int64_t> dropped = take["dropped_frames"].get<std::vector<std::int64_t>>();
  ASSERT_FALSE(dropped.empty()) << take.dump(2);
  const core::Take recorded = io::ReadC3d(dir / "rec" / "takes" / "take-angry-1" / "markers.c3d");
  for (const std::int64_t row : dropped) {
    ASSERT_LT(row, recorded.frame_count());
    for (int m = 0; m < recorded.marker_count(); ++m) EXPECT_FALSE(recorded.IsPresent(row, m)) << "row " << row;
  }
  const auto measured = [&](std::int64_t row) { return recorded.IsPresent(row, 0); };
  std::int64_t before = 0, after = 0;
  for (std::int64_t f = 0; f < recorded.frame_count(); ++f) {
    before += f < dropped.front() && measured(f) ? 1 : 0;
    after += f > dropped.back() && measured(f) ? 1 : 0;
  }
  EXPECT_GT(before, 0) << "nothing recorded before the disconnect";
  EXPECT_GT(after, 0) << "recording did not resume after the reconnect";
  bool lost = false, reconnected = false;
  for (const auto& event : take["events"]) {
    lost |= event["kind"] == "connection-lost";
    reconnected |= event["kind"] == "reconnected";
  }
  EXPECT_TRUE(lost && reconnected) << take["events"].dump(2);
}

}  // namespace
}  // namespace facecap::test

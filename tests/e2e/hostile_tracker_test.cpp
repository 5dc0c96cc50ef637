// `facecap record` against a hostile tracker (a hand-written QTM RT server in this process): the
// real binary under an address-space limit (RunBounded), each bomb answered by a clear message,
// an exit code, a peak resident memory far below the bomb's, and no empty or stuck take left in
// the session. Also `facecap recover` on journals such trackers left behind.
#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "acquisition/catalog/session_folder.h"
#include "acquisition/qtm/protocol.h"
#include "acquisition/recorder/journal.h"
#include "acquisition/recorder/recorder.h"
#include "core/io/c3d.h"
#include "tests/acquisition/fake_qtm_server.h"
#include "tests/e2e/e2e_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
namespace qtm = acq::qtm;
using namespace std::chrono_literals;

constexpr std::size_t kAddressSpaceMib = 2048;  // far below what the bombs asked for
constexpr long kPeakRssKib = 200 * 1024;        // what `record` may use here

// Waits until the client closes the connection (or the server goes), so the next connection
// gets the script again.
void HoldUntilClosed(int fd, const FakeServer* const* server) {
  char buffer[4096];
  while (!(*server && (*server)->stopping())) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    if (::recv(fd, buffer, sizeof(buffer), 0) <= 0) return;
  }
}

// A FakeServer whose script may use the server itself (stopping()).
struct HostileTracker {
  const FakeServer* self = nullptr;
  FakeServer server;
  explicit HostileTracker(std::function<void(int, const FakeServer* const*)> script)
      : server([this, script](int fd) { script(fd, &self); }) {
    self = &server;
  }
  std::string url() const { return "qtm://127.0.0.1:" + std::to_string(server.port()); }
};

acq::Frame OneMarkerFrame(std::uint32_t number) {
  acq::Frame f;
  f.frame_number = number;
  f.timestamp_us = static_cast<std::int64_t>(number) * 16667;
  f.positions = {static_cast<float>(number % 1000), 2.0f, 3.0f};
  f.residuals = {0.2f};
  return f;
}

// Sends `numbers` as frames at about 60 Hz (as a tracker would), then CaptureStopped.
void SendCapture(int fd, const std::vector<std::uint32_t>& numbers,
                 const std::function<std::string(std::uint32_t)>& packet_of) {
  for (const std::uint32_t n : numbers) {
    if (!qtm::SendAll(fd, packet_of(n), 1000)) return;
    std::this_thread::sleep_for(16ms);
  }
  qtm::SendAll(fd, qtm::EncodeEvent(qtm::EventId::kCaptureStopped), 1000);
}

BoundedRun Record(const fs::path& session, const std::string& source, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> argv = {FACECAP_CLI, "record", "--quiet", "--takes", "1", "--emotion", "neutral",
                                   "--session", session.string(), "--source", source};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return RunBounded(argv, kAddressSpaceMib);
}

void ExpectBounded(const BoundedRun& run) {
  std::printf("    peak resident memory %.1f MiB (exit %d)\n", static_cast<double>(run.peak_rss_kib) / 1024, run.exit_code);
  EXPECT_EQ(run.signal, 0) << run.output;
  EXPECT_GT(run.peak_rss_kib, 0);
  EXPECT_LT(run.peak_rss_kib, kPeakRssKib) << run.output;
}

std::vector<std::string> TakeFolders(const fs::path& session) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(session / "takes", ec)) names.push_back(entry.path().filename());
  return names;
}

// Parameters that would size a take by the tracker's word — a camera frequency of 1e300, an analog
// frequency of 1e12, 200,000 labels — are refused at start: exit 1 at once, the element named,
// nothing recorded.
TEST(HostileTracker, UnrecordableParametersAreRefusedAtStart) {
  struct Case {
    std::string xml, names;
  };
  const std::vector<Case> cases = {
      {FakeServer::ParametersXml("1e300", 1), "General/Frequency = '1e300'"},
      {FakeServer::ParametersXml("60", 1, 2, "1e12"), "Analog/Device 1/Frequency = '1e12'"},
      {FakeServer::ParametersXml("60", 200000), "The_3D/Labels = 200000"},
  };
  for (const Case& c : cases) {
    TempDir dir;
    HostileTracker tracker([&](int fd, const FakeServer* const* self) {
      if (FakeServer::Handshake(fd, c.xml)) HoldUntilClosed(fd, self);
    });
    const BoundedRun run = Record(dir / "session", tracker.url());
    EXPECT_EQ(run.exit_code, 1) << run.output;
    EXPECT_NE(run.output.find("cannot record from " + tracker.url()), std::string::npos) << run.output;
    EXPECT_NE(run.output.find(c.names), std::string::npos) << run.output;
    ExpectBounded(run);
    EXPECT_TRUE(TakeFolders(dir / "session").empty()) << c.names;
  }
}

// Every other frame carries an analog device of 2^32 − 1 channels and no samples: those frames are
// dropped and reported, the others make the take, and finalising it needs no more than they do.
TEST(HostileTracker, MisshapenAnalogFramesAreDroppedNotAllocated) {
  TempDir dir;
  HostileTracker tracker([&](int fd, const FakeServer* const* self) {
    if (!FakeServer::Handshake(fd, FakeServer::ParametersXml("60", 1, 2, "120"))) return;
    std::vector<std::uint32_t> numbers;
    for (std::uint32_t n = 1; n <= 60; ++n) numbers.push_back(n);
    SendCapture(fd, numbers, [](std::uint32_t n) {
      if (n % 2 == 0) return DataPacketWithAnalog(OneMarkerFrame(n), 1, 0xffffffffu, 0, {});
      return DataPacketWithAnalog(OneMarkerFrame(n), 1, 2, 2, {0.5f, 0.5f, -0.5f, -0.5f});
    });
    HoldUntilClosed(fd, self);
  });
  const BoundedRun run = Record(dir / "session", tracker.url());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  ExpectBounded(run);
  const fs::path take_dir = dir / "session" / "takes" / "take-neutral-1";
  const auto take = nlohmann::json::parse(ReadText(take_dir / "take.json"));
  EXPECT_EQ(take["frames"], 59);  // frames 1 … 59 by number, the even ones missing
  EXPECT_EQ(take["dropped_frame_count"], 29);
  bool reported = false;
  for (const auto& event : take["events"])
    reported |= event["text"].get<std::string>().find("analog device 1 sent 4294967295 channels") != std::string::npos;
  EXPECT_TRUE(reported) << take["events"].dump(2);
  const core::Take markers = io::ReadC3d(take_dir / "markers.c3d");
  ASSERT_EQ(markers.analog.size(), 2u);
  EXPECT_EQ(markers.analog[0].samples.size(), 2u * 59);
}

// A frame number that jumps by 2,000,000: the jump is not filled with missing rows (an event
// says where the numbering was rebased); a gap within --max-gap-frames still is.
TEST(HostileTracker, AFrameNumberJumpIsBoundedAndAGapWithinTheLimitIsKept) {
  TempDir dir;
  HostileTracker tracker([&](int fd, const FakeServer* const* self) {
    if (!FakeServer::Handshake(fd, FakeServer::ParametersXml("60", 1))) return;
    std::vector<std::uint32_t> numbers;
    for (std::uint32_t n = 1; n <= 60; ++n) numbers.push_back(n);
    for (std::uint32_t n = 81; n <= 120; ++n) numbers.push_back(n);  // 20 skipped
    for (std::uint32_t n = 2'000'121; n <= 2'000'180; ++n) numbers.push_back(n);
    SendCapture(fd, numbers, [](std::uint32_t n) {
      const qtm::ComponentType res[] = {qtm::ComponentType::k3dRes};
      return qtm::EncodeDataPacket(OneMarkerFrame(n), res);
    });
    HoldUntilClosed(fd, self);
  });
  const BoundedRun run = Record(dir / "session", tracker.url(), {"--max-gap-frames", "30"});
  ASSERT_EQ(run.exit_code, 0) << run.output;
  ExpectBounded(run);
  EXPECT_NE(run.output.find("frame numbers jumped from 120 to 2000121"), std::string::npos) << run.output;
  const fs::path take_dir = dir / "session" / "takes" / "take-neutral-1";
  EXPECT_LT(fs::file_size(take_dir / "markers.c3d"), 1u << 20);
  const auto take = nlohmann::json::parse(ReadText(take_dir / "take.json"));
  // 160 frames, the 20 believed missing ones, and for the jump what the host clock measured
  // between frames 120 and 2,000,121 (about one frame period, more if the sender was late), at
  // most --max-gap-frames: a few rows more, never 2,000,000.
  const int rows = take["frames"].get<int>();
  EXPECT_GE(rows, 180);
  EXPECT_LE(rows, 180 + 30);
  EXPECT_EQ(take["dropped_frame_count"].get<int>(), rows - 160);
  int jumps = 0;
  for (const auto& event : take["events"]) jumps += event["kind"] == "frame-jump" ? 1 : 0;
  EXPECT_EQ(jumps, 1) << take["events"].dump(2);
  const auto bad = RunBounded({FACECAP_CLI, "record", "--takes", "1", "--emotion", "neutral", "--session",
                               (dir / "other").string(), "--source", tracker.url(), "--max-gap-frames", "-1"},
                              kAddressSpaceMib);
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("--max-gap-frames"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "other"));
}

// Only malformed data after the handshake: a failure (exit 1) that says why, and no 0-frame take
// in the session or its catalog.
TEST(HostileTracker, OnlyMalformedDataIsAFailureNotAnEmptyTake) {
  TempDir dir;
  HostileTracker tracker([&](int fd, const FakeServer* const* self) {
    if (!FakeServer::Handshake(fd, FakeServer::ParametersXml("60", 1))) return;
    qtm::SendAll(fd, qtm::EncodePacket(qtm::PacketType::kData, std::string(24, '\x7f')), 1000);
    HoldUntilClosed(fd, self);
  });
  const BoundedRun run = Record(dir / "session", tracker.url());
  EXPECT_EQ(run.exit_code, 1) << run.output;
  ExpectBounded(run);
  EXPECT_NE(run.output.find("no marker frame arrived"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("QTM RT stream at byte"), std::string::npos) << run.output;
  EXPECT_TRUE(TakeFolders(dir / "session").empty());
  const auto [status, list] = RunCommand(std::string("'") + FACECAP_CLI + "' takes --json " + Quote(dir / "session"));
  ASSERT_EQ(status, 0) << list;
  EXPECT_EQ(nlohmann::json::parse(list).size(), 0u) << list;
}

// A bad source or audio URL is refused before anything touches the disk.
TEST(HostileTracker, AnInvalidUrlCreatesNoSessionFolder) {
  TempDir dir;
  const std::vector<std::vector<std::string>> cases = {
      {"--source", "bogus://x"},
      {"--source", "qtm://127.0.0.1:99999"},
      {"--source", "qtm://127.0.0.1?colour=1"},
      {"--source", "usb://xyz"},
      {"--source", "replay://" + (dir / "no-such-file.c3d").string()},
      {"--source", "qtm://127.0.0.1:1", "--audio", "http://x"},
      {"--source", "qtm://127.0.0.1:1", "--audio", "pulse://"},
  };
  for (const auto& args : cases) {
    std::vector<std::string> argv = {FACECAP_CLI, "record", "--takes", "1", "--emotion", "neutral", "--session",
                                     (dir / "new").string()};
    argv.insert(argv.end(), args.begin(), args.end());
    const BoundedRun run = RunBounded(argv, kAddressSpaceMib);
    EXPECT_EQ(run.exit_code, 1) << args.back() << ": " << run.output;
    EXPECT_NE(run.output.find("facecap: error:"), std::string::npos) << run.output;
    EXPECT_FALSE(fs::exists(dir / "new")) << args.back();
  }
}

// Journals a hostile tracker left with the old recorder: one whose analog would need 1e10 samples
// per row and 2^32 channels is recovered (its analog left out), one whose frame rate is 1e300 is
// set aside once; the next `recover` and `record` are clean, within bounded memory.
TEST(HostileTracker, JournalsThatWouldNeedUnboundedMemoryDoNotStickTheSession) {
  TempDir dir;
  const fs::path session = dir / "session";
  acq::CreateSession(session, acq::DefaultSessionInfo(session));
  auto write_journal = [&](const std::string& id, acq::StreamDescription d, bool hostile_blocks) {
    fs::create_directories(session / "takes" / id);
    core::TakeInfo info;
    info.take_id = id;
    info.rate_hz = 60.0;
    acq::JournalWriter writer(session / "takes" / id / acq::kJournalFileName, d, info.ToJson());
    for (std::uint32_t n = 1; n <= 30; ++n) {
      acq::Frame f = OneMarkerFrame(n);
      f.received_ns = n * 16'666'667;
      if (hostile_blocks) f.analog.push_back({1, 0, 0xffffffffu, 0, {}});
      writer.Append(f);
    }
  };
  acq::StreamDescription d;
  d.rate_hz = 60;
  d.marker_names = {"M1"};
  d.analog = {{"sync", "V", 1e12, 1}};
  write_journal("old-1", d, true);
  d.rate_hz = 1e300;
  d.analog.clear();
  write_journal("bad-1", d, false);

  const BoundedRun first = RunBounded({FACECAP_CLI, "recover", session.string()}, kAddressSpaceMib);
  EXPECT_EQ(first.exit_code, 1) << first.output;  // the set-aside journal is reported, once
  ExpectBounded(first);
  EXPECT_NE(first.output.find("recovered old-1: 30 frames"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("set aside bad-1"), std::string::npos) << first.output;
  EXPECT_TRUE(fs::exists(session / "takes" / "bad-1" / acq::kSetAsideJournalFileName));
  const auto take = nlohmann::json::parse(ReadText(session / "takes" / "old-1" / "take.json"));
  EXPECT_EQ(take["frames"], 30);

  const BoundedRun again = RunBounded({FACECAP_CLI, "recover", session.string()}, kAddressSpaceMib);
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("0 take(s) recovered, 1 already complete, 0 failed, 0 set aside"), std::string::npos)
      << again.output;
  // `record` recovers first: nothing left to trip over.
  const BoundedRun record =
      Record(session, "replay://" + (session / "takes" / "old-1" / "markers.c3d").string(), {"--speed", "50"});
  EXPECT_EQ(record.exit_code, 0) << record.output;
  ExpectBounded(record);
  EXPECT_EQ(record.output.find("could not recover"), std::string::npos) << record.output;
  EXPECT_TRUE(fs::exists(session / "takes" / "take-neutral-1" / "markers.c3d")) << record.output;
}

}  // namespace
}  // namespace facecap::test

// What a hostile or broken source can do to a take, and what the recorder makes of it: frame
// numbers that jump (bounded gaps, rebased numbering, an event), descriptions and analog blocks
// that lie about their size (refused at Begin, left out when finalising an older journal), the
// per-take memory limit, journals that can never make a take (set aside once, not failed for
// ever) and takes that received nothing (discarded by the recording workflow).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "acquisition/catalog/catalog.h"
#include "acquisition/recorder/journal.h"
#include "acquisition/recorder/recorder.h"
#include "acquisition/recorder/recording_session.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "tests/acquisition/fake_qtm_server.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

StreamDescription Description(int markers, int analog_channels = 0, double analog_rate_hz = 200.0) {
  StreamDescription d;
  d.rate_hz = 100.0;
  for (int m = 0; m < markers; ++m) d.marker_names.push_back("M" + std::to_string(m + 1));
  for (int c = 0; c < analog_channels; ++c) d.analog.push_back({"ch" + std::to_string(c + 1), "V", analog_rate_hz, 1});
  return d;
}

TakeInfo Info(const std::string& id) {
  TakeInfo info;
  info.take_id = id;
  info.sentence_id = "s001";
  info.emotion = "happy";
  info.take_number = 1;
  info.rate_hz = 100.0;
  return info;
}

// Frame `number` arriving at `received_ns`, every marker at (number, row, 0).
Frame MakeFrame(std::uint32_t number, std::int64_t received_ns, int markers) {
  Frame f;
  f.frame_number = number;
  f.timestamp_us = received_ns / 1000;
  f.received_ns = received_ns;
  for (int m = 0; m < markers; ++m) {
    f.positions.push_back(static_cast<float>(number % 100000));
    f.positions.push_back(static_cast<float>(m));
    f.positions.push_back(0.0f);
    f.residuals.push_back(0.1f);
  }
  return f;
}

constexpr std::int64_t kFrameNs = 10'000'000;  // 100 Hz

nlohmann::json TakeJson(const fs::path& session, const std::string& id) {
  return nlohmann::json::parse(io::ReadFileBytes(session / "takes" / id / "take.json"));
}

std::vector<std::string> EventKinds(const nlohmann::json& take) {
  std::vector<std::string> kinds;
  for (const auto& e : take["events"]) kinds.push_back(e["kind"]);
  return kinds;
}

bool AnyContains(const std::vector<std::string>& texts, const std::string& part) {
  return std::any_of(texts.begin(), texts.end(), [&](const std::string& t) { return t.find(part) != std::string::npos; });
}

// 180 real frames with a jump of 2,000,000 in their numbering: 180 rows (the host clock says one
// frame period went by), not 2,000,180 — and take.json says where the numbering was rebased.
TEST(HostileRecording, AFrameNumberJumpIsNotFilledWithMissingRows) {
  test::TempDir session;
  TakeRecorder recorder;
  recorder.Begin(session.path(), Info("jump-1"), Description(3));
  std::int64_t t = 1'000'000'000;
  for (std::uint32_t n = 1; n <= 90; ++n, t += kFrameNs) recorder.Add(MakeFrame(n, t, 3));
  for (std::uint32_t n = 2'000'091; n <= 2'000'180; ++n, t += kFrameNs) recorder.Add(MakeFrame(n, t, 3));
  const TakeSummary summary = recorder.Finish();
  EXPECT_EQ(summary.frames_received, 180);
  EXPECT_EQ(summary.rows, 180);
  EXPECT_EQ(summary.dropped_frames, 0);
  EXPECT_TRUE(AnyContains(summary.warnings, "frame numbers jumped from 90 to 2000091")) << summary.warnings.size();
  const core::Take take = io::ReadC3d(session / "takes/jump-1/markers.c3d");
  ASSERT_EQ(take.frame_count(), 180);
  EXPECT_EQ(take.positions(89, 0), 90.0f);
  EXPECT_EQ(take.positions(90, 0), static_cast<float>(2'000'091 % 100000));  // right after, rebased
  EXPECT_LT(fs::file_size(session / "takes/jump-1/markers.c3d"), 64u << 10);
  const auto json = TakeJson(session.path(), "jump-1");
  EXPECT_EQ(json["frames"], 180);
  EXPECT_EQ(json["tracker_first_frame"], 1);
  ASSERT_EQ(EventKinds(json), (std::vector<std::string>{"frame-jump"}));
  EXPECT_NEAR(json["events"][0]["time_s"].get<double>(), 0.9, 1e-9);
  EXPECT_NE(json["events"][0]["text"].get<std::string>().find("from 90 to 2000091"), std::string::npos);
}

// Within max_gap_frames a gap is believed (missing rows); beyond it the host clock's measure of
// the gap is recorded, at most max_gap_frames rows; a numbering that starts again follows on.
TEST(HostileRecording, GapsUpToMaxGapFramesAreRowsLargerOnesFollowTheHostClock) {
  test::TempDir session;
  RecorderOptions options;
  options.max_gap_frames = 5;
  TakeRecorder recorder(options);
  recorder.Begin(session.path(), Info("gaps-1"), Description(1));
  std::int64_t t = 1'000'000'000;
  recorder.Add(MakeFrame(10, t, 1));
  recorder.Add(MakeFrame(16, t += 6 * kFrameNs, 1));       // 5 skipped: believed
  recorder.Add(MakeFrame(1000, t += 3 * kFrameNs, 1));     // a jump; the host clock saw 2 missing frames
  recorder.Add(MakeFrame(1001, t += kFrameNs, 1));
  recorder.Add(MakeFrame(50'000, t += 100 * kFrameNs, 1));  // a jump; the host clock saw 99: at most 5
  recorder.Add(MakeFrame(1, t += kFrameNs, 1));             // the numbering starts again
  recorder.Add(MakeFrame(2, t += kFrameNs, 1));
  const TakeSummary summary = recorder.Finish();
  // Rows: 10→0, 16→6, 1000→9, 1001→10, 50000→16, 1→17, 2→18.
  EXPECT_EQ(summary.rows, 19);
  EXPECT_EQ(summary.dropped_frames, 19 - 7);
  const auto json = TakeJson(session.path(), "gaps-1");
  EXPECT_EQ(json["dropped_frames"], nlohmann::json::array({1, 2, 3, 4, 5, 7, 8, 11, 12, 13, 14, 15}));
  EXPECT_EQ(EventKinds(json), (std::vector<std::string>(3, "frame-jump")));
  const core::Take take = io::ReadC3d(session / "takes/gaps-1/markers.c3d");
  EXPECT_EQ(take.positions(16, 0), 50000.0f);
  EXPECT_EQ(take.positions(18, 0), 2.0f);
  RecorderOptions bad;
  bad.max_gap_frames = -1;
  EXPECT_THROW(bad.Check(), OptionsError);
}

// Descriptions a take cannot hold are refused before anything is created, naming the field.
TEST(HostileRecording, UnrecordableDescriptionsAreRefusedAtBegin) {
  test::TempDir session;
  TakeRecorder recorder;
  auto expect_refused = [&](const StreamDescription& d, const std::string& names) {
    try {
      recorder.Begin(session.path(), Info("refused-1"), d);
      ADD_FAILURE() << "accepted: " << names;
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find(names), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(session / "takes/refused-1"));
  };
  StreamDescription d = Description(2);
  d.rate_hz = 1e300;
  expect_refused(d, "rate_hz = 1e+300");
  expect_refused(Description(2, 1, 1e12), "analog[0].rate_hz = 1e+12");
  expect_refused(Description(70000), "70000 labels");
  expect_refused(Description(1, 5000), "5000 channels");
  d = Description(1, 1, 1e6);
  d.rate_hz = 1;  // a million samples per frame
  expect_refused(d, "samples per");
}

// Journals from before the recorder checked anything: a finaliser that trusted them needed 2^32
// channels or 1e10 samples per row. Now the lying parts are left out, with a warning, and the
// rest of the take is recovered.
TEST(HostileRecording, LyingAnalogInAJournalIsLeftOutNotAllocated) {
  test::TempDir session;
  const fs::path dir = session / "takes" / "old-1";
  fs::create_directories(dir);
  StreamDescription d = Description(1, 2);
  d.analog.push_back({"fast", "V", 1e12, 2});  // a second device, at a trillion samples a second
  {
    JournalWriter writer(dir / kJournalFileName, d, Info("old-1").ToJson());
    for (std::uint32_t n = 1; n <= 20; ++n) {
      Frame f = MakeFrame(n, n * kFrameNs, 1);
      if (n % 2 == 0) f.analog.push_back({1, 2 * n, 0xffffffffu, 0, {}});  // 2^32 − 1 channels, no samples
      else f.analog.push_back({1, 2 * n, 2, 2, {1, 2, 3, 4}});
      writer.Append(f);
    }
  }  // not closed: a crash
  const RecoverySummary summary = RecoverSession(session.path());
  ASSERT_EQ(summary.takes.size(), 1u) << (summary.failures.empty() ? "" : summary.failures.front());
  const TakeSummary& take = summary.takes[0];
  EXPECT_EQ(take.rows, 20);
  EXPECT_TRUE(AnyContains(take.warnings, "10 analog blocks unlike the stream's announced analog devices"));
  EXPECT_TRUE(AnyContains(take.warnings, "analog device 1 sent 4294967295 channels, the stream announced 2"));
  EXPECT_TRUE(AnyContains(take.warnings, "1 of 3 analog channels left out"));
  const core::Take c3d = io::ReadC3d(dir / "markers.c3d");
  ASSERT_EQ(c3d.analog.size(), 2u);
  ASSERT_EQ(c3d.analog[0].samples.size(), 40u);
  EXPECT_EQ(c3d.analog[0].samples[0], 1.0f);
  EXPECT_TRUE(std::isnan(c3d.analog[0].samples[2]));  // frame 2's block was left out
}

// A journal whose content can never make a take (a frame rate of 1e300) is set aside once, with
// the reason; the next recovery (and every `facecap record`, which recovers first) is clean.
TEST(HostileRecording, AJournalThatCannotMakeATakeIsSetAsideOnce) {
  test::TempDir session;
  const fs::path dir = session / "takes" / "bad-1";
  fs::create_directories(dir);
  StreamDescription d = Description(1);
  d.rate_hz = 1e300;
  {
    JournalWriter writer(dir / kJournalFileName, d, Info("bad-1").ToJson());
    writer.Append(MakeFrame(1, kFrameNs, 1));
  }
  const RecoverySummary first = RecoverSession(session.path());
  EXPECT_TRUE(first.takes.empty());
  EXPECT_TRUE(first.failures.empty());
  ASSERT_EQ(first.set_aside.size(), 1u);
  EXPECT_NE(first.set_aside[0].find("rate_hz in [0.1, 100000] Hz"), std::string::npos) << first.set_aside[0];
  EXPECT_NE(first.set_aside[0].find(kSetAsideJournalFileName), std::string::npos) << first.set_aside[0];
  EXPECT_FALSE(fs::exists(dir / kJournalFileName));
  EXPECT_TRUE(fs::exists(dir / kSetAsideJournalFileName));
  const RecoverySummary again = RecoverSession(session.path());
  EXPECT_TRUE(again.takes.empty() && again.failures.empty() && again.set_aside.empty());
}

// The per-take limit: a live take stops at max_take_bytes of journal, keeping what came before;
// a longer journal (written with a higher limit) is finalised up to the limit, never failed.
TEST(HostileRecording, ATakeStaysWithinItsMemoryLimit) {
  test::TempDir session;
  RecorderOptions options;
  options.max_take_bytes = 1u << 20;
  const int markers = 1000;  // ≈ 16 KB a frame record
  {
    TakeRecorder recorder(options);
    recorder.Begin(session.path(), Info("big-1"), Description(markers));
    std::uint32_t n = 1;
    try {
      for (; n <= 1000; ++n) recorder.Add(MakeFrame(n, n * kFrameNs, markers));
      ADD_FAILURE() << "1000 frames of 16 KB fit 1 MiB";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("per-take limit"), std::string::npos) << e.what();
    }
    EXPECT_EQ(recorder.frames(), n - 1);
    // Records up to the limit, plus the header (1000 marker names).
    EXPECT_LE(fs::file_size(session / "takes/big-1" / kJournalFileName), options.max_take_bytes + (64u << 10));
    const TakeSummary summary = recorder.Finish();
    EXPECT_EQ(summary.rows, static_cast<std::int64_t>(n - 1));
  }
  // Recorded with the default limit, finalised with a small one: the first rows that fit.
  {
    TakeRecorder recorder;
    recorder.Begin(session.path(), Info("big-2"), Description(markers));
    for (std::uint32_t n = 1; n <= 200; ++n) recorder.Add(MakeFrame(n, n * kFrameNs, markers));
  }  // interrupted
  const fs::path dir = session / "takes" / "big-2";
  const TakeSummary summary = FinaliseTake(session.path(), dir, /*recovered=*/true, options);
  EXPECT_GT(summary.rows, 0);
  EXPECT_LT(summary.rows, 200);
  EXPECT_TRUE(AnyContains(summary.warnings, "more than the per-take limit reads")) << summary.warnings.size();
  EXPECT_TRUE(AnyContains(summary.warnings, "more than the per-take limit allows")) << summary.warnings.size();
  EXPECT_EQ(io::ReadC3d(dir / "markers.c3d").frame_count(), summary.rows);
  EXPECT_EQ(TakeJson(session.path(), "big-2")["journal_bytes"], fs::file_size(dir / kJournalFileName));
  // Finalised from this journal: a later recovery leaves it alone.
  EXPECT_EQ(RecoverSession(session.path(), options).already_final, 2);
}

// A take during which no frame arrived is no take: discarded, its folder gone, the failure says
// why — here a tracker whose every frame is malformed after the handshake.
TEST(HostileRecording, ATakeWithoutFramesLeavesNothingBehind) {
  std::atomic<bool> done{false};
  test::FakeServer server([&](int fd) {
    if (!test::FakeServer::Handshake(fd, test::FakeServer::ParametersXml("100", 1))) return;
    std::string garbage = qtm::EncodePacket(qtm::PacketType::kData, std::string(20, '\xff'));
    qtm::SendAll(fd, garbage, 1000);
    for (int i = 0; i < 20 && !done; ++i) std::this_thread::sleep_for(10ms);
  });
  struct Finish {
    std::atomic<bool>& done;
    ~Finish() { done = true; }
  } finish{done};
  test::TempDir session;
  RecordingOptions options;
  options.source_url = "qtm://127.0.0.1:" + std::to_string(server.port());
  RecordingWaiter waiter;
  RecordingSession recording(session.path(), options, waiter.Callbacks());
  recording.Start();
  ASSERT_TRUE(waiter.WaitForStream(5s));
  waiter.ExpectTake();
  TakeRequest request;
  request.info = Info("empty-1");
  recording.StartTake(request);
  // Wait until the take has begun and the tracker has failed at least once, then end it.
  ASSERT_TRUE([&] {
    for (int i = 0; i < 500; ++i) {
      if (recording.recording() && !waiter.status().markers.last_error.empty()) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }());
  recording.StopTake();
  RecordingWaiter::Outcome outcome;
  for (int i = 0; i < 100 && !(outcome = waiter.WaitForTake(recording, 100ms)).done; ++i) {
  }
  ASSERT_TRUE(outcome.done);
  EXPECT_FALSE(outcome.finished.has_value());
  ASSERT_EQ(outcome.errors.size(), 1u);
  EXPECT_NE(outcome.errors[0].find("no marker frame arrived"), std::string::npos) << outcome.errors[0];
  EXPECT_NE(outcome.errors[0].find("QTM RT stream at byte"), std::string::npos) << outcome.errors[0];
  recording.Stop();
  EXPECT_FALSE(fs::exists(session / "takes/empty-1"));
  EXPECT_FALSE(Catalog::Open(session.path()).FindTake("empty-1").has_value());
}

}  // namespace
}  // namespace facecap::acq

// Replay source: exact frames from real files on disk at speed 0, real-time pacing at speed 1 and
// 4 measured from the frames' own timestamps, looping, the finished state, bad files and URLs.
#include <algorithm>
#include <bit>
#include <cmath>

#include <gtest/gtest.h>

#include "acquisition/replay/replay_source.h"
#include "acquisition/usb/simulated_usb_device.h"
#include "core/error.h"
#include "core/io/registry.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

using namespace std::chrono_literals;

bool SameBits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

// A take with gaps, two analog channels at 5 samples per frame and events, first frame 11.
core::Take MakeTake(std::int64_t frames, double rate_hz) {
  core::Take take = SimulatedUsbDevice::SyntheticTake(6, frames, rate_hz, test::Seed(), 2, 5, 9);
  take.first_frame = 11;
  take.analog[1].unit = "mV";
  take.events = {{"Jaw open", 0.5 * static_cast<double>(frames) / rate_hz, "General", ""}};
  return take;
}

// All frames until the source finishes (bounded by `limit`).
std::vector<Frame> Drain(MarkerSource& source, std::chrono::milliseconds limit) {
  std::vector<Frame> frames;
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto frame = source.NextFrame(20ms))
      frames.push_back(std::move(*frame));
    else if (source.status().state == SourceState::kFinished)
      break;
  }
  return frames;
}

void ExpectFramesMatch(const std::vector<Frame>& frames, const core::Take& take) {
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(take.frame_count()));
  for (std::int64_t row = 0; row < take.frame_count(); ++row) {
    const Frame& frame = frames[static_cast<std::size_t>(row)];
    ASSERT_EQ(frame.frame_number, take.first_frame + row);
    EXPECT_EQ(frame.timestamp_us, std::llround(static_cast<double>(row) * 1e6 / take.rate_hz));
    ASSERT_EQ(frame.positions.size(), static_cast<std::size_t>(3 * take.marker_count()));
    for (int i = 0; i < 3 * take.marker_count(); ++i) ASSERT_TRUE(SameBits(frame.positions[i], take.positions(row, i))) << row;
    ASSERT_EQ(frame.residuals.size(), static_cast<std::size_t>(take.marker_count()));
    for (int m = 0; m < take.marker_count(); ++m) ASSERT_EQ(frame.residuals[m], take.residuals(row, m));
    ASSERT_EQ(frame.analog.size(), take.analog.empty() ? 0u : 1u);
    if (take.analog.empty()) continue;
    const AnalogBlock& block = frame.analog[0];
    ASSERT_EQ(block.channel_count, take.analog.size());
    ASSERT_EQ(block.samples_per_channel, 5u);
    EXPECT_EQ(block.first_sample, 5 * row);
    for (std::size_t c = 0; c < take.analog.size(); ++c)
      for (int s = 0; s < 5; ++s) ASSERT_TRUE(SameBits(block.samples[c * 5 + s], take.analog[c].samples[5 * row + s]));
  }
}

TEST(ReplaySource, PlaysEveryFrameOfAFileExactlyAtSpeedZero) {
  test::TempDir dir;
  const auto path = dir / "take.c3d";
  io::WriteTake(MakeTake(120, 100.0), path);
  const core::Take reference = io::ReadTake(path);  // what the file holds, as every reader sees it

  ReplaySourceOptions options;
  options.file = path;
  options.speed = 0;
  options.queue_capacity = 8;  // forces back-pressure: nothing may be dropped
  ReplaySource source(options);
  source.Start();
  const std::vector<Frame> frames = Drain(source, 10s);
  ExpectFramesMatch(frames, reference);
  const SourceStatus status = source.status();
  EXPECT_EQ(status.state, SourceState::kFinished);
  EXPECT_NE(status.message.find("end of file"), std::string::npos);
  EXPECT_EQ(status.frames_received, 120u);
  EXPECT_EQ(status.frames_dropped, 0u);
  EXPECT_FALSE(source.NextFrame(10ms));

  const StreamDescription description = source.description();
  EXPECT_EQ(description.rate_hz, 100.0);
  EXPECT_EQ(description.marker_names, reference.marker_names);
  ASSERT_EQ(description.analog.size(), 2u);
  EXPECT_EQ(description.analog[1].name, reference.analog[1].name);
  EXPECT_EQ(description.analog[1].unit, "mV");
  EXPECT_EQ(description.analog[1].rate_hz, 500.0);
  const std::vector<SourceEvent> events = source.TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].text, "Jaw open");
}

TEST(ReplaySource, PlaysOtherFormatsThroughTheRegistry) {
  test::TempDir dir;
  const auto path = dir / "take.trc";
  core::Take take = MakeTake(40, 60.0);
  take.analog.clear();  // TRC holds markers only
  io::WriteTake(take, path);
  const core::Take reference = io::ReadTake(path);
  ReplaySource source(ParseReplayUrl("replay://" + path.string() + "?speed=0"));
  source.Start();
  ExpectFramesMatch(Drain(source, 10s), reference);
}

// Wall-clock emission of the frames against their own timestamps (the take's clock). This VM
// pauses its vCPUs for tens of milliseconds now and then (up to ~0.2 s under a parallel ctest), so
// a frame may come late — even the first, which anchors the times. The pacing is judged against
// the median offset of emission from schedule: no frame comes early, and most are on time. A
// wrong speed or a drift (late frames pushing later ones back) spreads the offsets and fails.
struct Timing {
  double wall_s = 0, take_s = 0;
  double earliest_s = 0;     // the earliest frame's offset below the median (≤ 0)
  double on_time_share = 0;  // frames within 20 ms of the median offset
};
Timing Measure(double speed) {
  ReplaySourceOptions options;
  options.file = "memory";
  options.speed = speed;
  ReplaySource source(MakeTake(50, 50.0), options);  // a one-second take
  source.Start();
  const std::vector<Frame> frames = Drain(source, 5s);
  EXPECT_EQ(frames.size(), 50u);
  Timing timing;
  if (frames.size() < 2) return timing;
  timing.wall_s = static_cast<double>(frames.back().received_ns - frames.front().received_ns) / 1e9;
  timing.take_s = static_cast<double>(frames.back().timestamp_us - frames.front().timestamp_us) / 1e6;
  std::vector<double> offset;
  for (const Frame& frame : frames) {
    const double wall = static_cast<double>(frame.received_ns - frames.front().received_ns) / 1e9;
    const double due = static_cast<double>(frame.timestamp_us - frames.front().timestamp_us) / 1e6 / speed;
    offset.push_back(wall - due);
  }
  std::vector<double> sorted = offset;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  timing.earliest_s = *std::min_element(offset.begin(), offset.end()) - median;
  const auto on_time = std::count_if(offset.begin(), offset.end(), [&](double o) { return std::abs(o - median) < 0.02; });
  timing.on_time_share = static_cast<double>(on_time) / static_cast<double>(offset.size());
  return timing;
}

TEST(ReplaySource, SpeedOneTakesRealTime) {
  const Timing timing = Measure(1.0);
  EXPECT_DOUBLE_EQ(timing.take_s, 0.98);
  EXPECT_GT(timing.earliest_s, -0.01);
  EXPECT_GT(timing.on_time_share, 0.8);
  EXPECT_GT(timing.wall_s, 0.7);  // at speed 4 it would be 0.245 s; late frames are judged by the offsets
}

TEST(ReplaySource, SpeedFourIsFourTimesFaster) {
  const Timing timing = Measure(4.0);
  EXPECT_GT(timing.earliest_s, -0.01);
  EXPECT_GT(timing.on_time_share, 0.8);
  EXPECT_GT(timing.wall_s, 0.15);  // at speed 1 the offsets would spread by 0.73 s and fail on_time_share
}

TEST(ReplaySource, LoopsWithFrameNumbersThatKeepCounting) {
  const core::Take take = MakeTake(10, 100.0);
  ReplaySourceOptions options;
  options.speed = 0;
  options.loop = true;
  ReplaySource source(take, options);
  source.Start();
  std::vector<Frame> frames;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (frames.size() < 25 && std::chrono::steady_clock::now() < deadline)
    if (auto frame = source.NextFrame(20ms)) frames.push_back(std::move(*frame));
  source.Stop();
  ASSERT_EQ(frames.size(), 25u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].frame_number, 11 + i);
    EXPECT_TRUE(SameBits(frames[i].positions[4], take.positions(static_cast<std::int64_t>(i % 10), 4)));
    EXPECT_EQ(frames[i].analog[0].first_sample, 5 * i);
  }
  EXPECT_EQ(source.status().state, SourceState::kFinished);
  EXPECT_EQ(source.status().message, "stopped");
}

TEST(ReplaySource, StopDuringRealTimePlaybackIsPrompt) {
  ReplaySourceOptions options;
  options.speed = 1e-5;  // the next frame is due in 1 000 s
  ReplaySource source(MakeTake(100, 100.0), options);
  source.Start();
  ASSERT_TRUE(source.NextFrame(1s));
  const auto before = std::chrono::steady_clock::now();
  source.Stop();
  // Stop does not wait for the schedule: a stop that waited would take 1 000 s.
  EXPECT_LT(std::chrono::steady_clock::now() - before, 100s);
}

TEST(ReplaySource, BadFilesFailInStartWithTheReadersMessage) {
  test::TempDir dir;
  ReplaySourceOptions options;
  options.file = dir / "missing.c3d";
  ReplaySource missing(options);
  EXPECT_THROW(missing.Start(), Error);
  EXPECT_EQ(missing.status().state, SourceState::kDisconnected);
  EXPECT_NE(missing.status().message.find("missing.c3d"), std::string::npos) << missing.status().message;

  options.file = dir / "garbage.c3d";
  test::WriteText(options.file, "this is not a marker file\n");
  ReplaySource garbage(options);
  try {
    garbage.Start();
    FAIL() << "no error for a garbage file";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("garbage.c3d"), std::string::npos) << error.what();
  }
  EXPECT_FALSE(garbage.NextFrame(10ms));
}

TEST(ReplaySource, UrlsAndOptions) {
  ReplaySourceOptions options = ParseReplayUrl("replay:///data/take 1.c3d?speed=2.5&loop=1");
  EXPECT_EQ(options.file, "/data/take 1.c3d");
  EXPECT_EQ(options.speed, 2.5);
  EXPECT_TRUE(options.loop);
  options = ParseReplayUrl("replay://take.tsv");
  EXPECT_EQ(options.file, "take.tsv");
  EXPECT_EQ(options.speed, 1.0);
  EXPECT_FALSE(options.loop);
  EXPECT_EQ(ParseReplayUrl("replay://t.c3d?speed=0").speed, 0.0);
  for (const char* bad : {"replay://", "replay://t.c3d?speed=fast", "replay://t.c3d?speed=-1", "replay://t.c3d?pace=2",
                          "file://t.c3d", "replay://t.c3d?loop=maybe"})
    EXPECT_THROW(ParseReplayUrl(bad), OptionsError) << bad;
  ReplaySourceOptions bad;
  bad.speed = -2;
  try {
    bad.Check();
    FAIL();
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("speed = -2"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace facecap::acq

// The frame queue, events and status every marker source shares (SourceChannel), and that each
// source's NextFrame ends its wait when the source stops.
#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <thread>

#include "acquisition/marker_source.h"
#include "acquisition/qtm/qtm_client.h"
#include "acquisition/qtm/tracker_server.h"
#include "acquisition/replay/replay_source.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

using namespace std::chrono_literals;

Frame Numbered(std::uint32_t n) {
  Frame frame;
  frame.frame_number = n;
  return frame;
}

TEST(SourceChannel, DropOldestCountsEveryDropOnce) {
  SourceChannel channel(3, SourceChannel::WhenFull::kDropOldest);
  for (std::uint32_t n = 1; n <= 7; ++n)
    ASSERT_TRUE(channel.Push(Numbered(n), [](SourceStatus& status) { ++status.frames_received; }));
  EXPECT_EQ(channel.queue_drops(), 4u);
  const SourceStatus status = channel.status();
  EXPECT_EQ(status.frames_dropped, 4u);
  EXPECT_EQ(status.frames_received, 7u);
  for (std::uint32_t n = 5; n <= 7; ++n) EXPECT_EQ(channel.NextFrame(0ms)->frame_number, n);  // the newest stay
  EXPECT_FALSE(channel.NextFrame(0ms));
}

TEST(SourceChannel, WaitWhenFullHoldsTheProducerUntilRoomOrClose) {
  SourceChannel channel(1, SourceChannel::WhenFull::kWait);
  ASSERT_TRUE(channel.Push(Numbered(1)));
  auto second = std::async(std::launch::async, [&] { return channel.Push(Numbered(2)); });
  EXPECT_EQ(second.wait_for(50ms), std::future_status::timeout);  // held: the queue is full
  EXPECT_EQ(channel.NextFrame(10s)->frame_number, 1u);
  ASSERT_EQ(second.wait_for(30s), std::future_status::ready);
  EXPECT_TRUE(second.get());
  auto third = std::async(std::launch::async, [&] { return channel.Push(Numbered(3)); });
  channel.Close();
  ASSERT_EQ(third.wait_for(30s), std::future_status::ready);
  EXPECT_FALSE(third.get());  // closed: nothing queued
  EXPECT_EQ(channel.NextFrame(10s)->frame_number, 2u);  // what was queued stays readable
  EXPECT_FALSE(channel.NextFrame(30s));                  // then at once, without waiting out 30 s
  EXPECT_FALSE(channel.SleepUntil(std::chrono::steady_clock::now() + 30s));
  channel.Open();
  EXPECT_FALSE(channel.closed());
}

TEST(SourceChannel, EventsAndStateChanges) {
  SourceChannel channel(4, SourceChannel::WhenFull::kDropOldest);
  channel.PushEvent(SourceEvent::Kind::kCaptureStarted, "go", 5);
  channel.SetState(SourceState::kStreaming, "streaming");
  channel.SetState(SourceState::kStreaming, "streaming");  // the same pair: no change
  EXPECT_EQ(channel.status().status_sequence, 1u);
  const auto events = channel.TakeEvents();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].text, "go");
  EXPECT_TRUE(channel.TakeEvents().empty());
  // kFinished ends a consumer's wait once the queue is empty.
  auto next = std::async(std::launch::async, [&] { return channel.NextFrame(30s); });
  channel.SetState(SourceState::kFinished, "end");
  ASSERT_EQ(next.wait_for(30s), std::future_status::ready);
  EXPECT_FALSE(next.get());
}

// A consumer blocked in NextFrame returns when the source stops, for every kind of source.
TEST(SourceChannel, NextFrameWakesWhenTheSourceStops) {
  core::Take take({"A"}, 10, 100.0);
  qtm::EmulatedTrackerOptions tracker_options;
  tracker_options.port = 0;
  tracker_options.autostart = false;
  qtm::EmulatedTracker tracker({take}, tracker_options);
  tracker.Start();
  qtm::QtmClientOptions client_options;
  client_options.port = tracker.port();
  qtm::QtmClient client(client_options);
  ReplaySourceOptions replay_options;
  replay_options.speed = 0.001;  // a frame every 10 s: the consumer would wait
  ReplaySource replay(take, replay_options);
  for (MarkerSource* source : std::initializer_list<MarkerSource*>{&client, &replay}) {
    source->Start();
    if (source == &replay) {
      ASSERT_TRUE(source->NextFrame(30s));  // frame 0 comes at once
    }
    auto next = std::async(std::launch::async, [&] { return source->NextFrame(std::chrono::minutes(10)); });
    EXPECT_EQ(next.wait_for(100ms), std::future_status::timeout);  // waiting: nothing to read
    source->Stop();
    ASSERT_EQ(next.wait_for(60s), std::future_status::ready) << "NextFrame did not wake on Stop";
    EXPECT_FALSE(next.get());
  }
}

}  // namespace
}  // namespace facecap::acq

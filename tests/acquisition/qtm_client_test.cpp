// QtmClient against the emulated tracker over loopback, and against a fake server sending garbage.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <functional>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "acquisition/qtm/protocol.h"
#include "acquisition/qtm/qtm_client.h"
#include "acquisition/qtm/tracker_server.h"
#include "tests/acquisition/fake_qtm_server.h"
#include "tests/acquisition/qtm_client_support.h"
#include "core/error.h"
#include "core/log.h"
#include "tests/test_support.h"

namespace facecap::acq::qtm {
namespace {

using namespace std::chrono_literals;
TEST(QtmClient, ReceivesEveryFrameOfATakeInOrder) {
  const core::Take take = MakeTake(120, 120.0, 1);
  EmulatedTracker tracker({take}, TrackerOptions());
  tracker.Start();
  QtmClient client(ClientOptions(tracker.port()));
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return client.status().state == SourceState::kStreaming; }));
  const StreamDescription d = client.description();
  EXPECT_EQ(d.rate_hz, 120.0);
  EXPECT_EQ(d.marker_names, take.marker_names);
  ASSERT_EQ(d.analog.size(), 1u);
  EXPECT_EQ(d.analog[0].name, "sync");
  EXPECT_EQ(d.analog[0].rate_hz, 240.0);
  EXPECT_EQ(client.stats().version_minor, 28);

  ASSERT_TRUE(client.StartCapture());
  std::vector<SourceEvent> events;
  const std::vector<Frame> frames = CollectCapture(client, events, 5000ms);
  EXPECT_TRUE(HasEvent(events, SourceEvent::Kind::kCaptureStarted));
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(take.frame_count()));
  for (std::size_t row = 0; row < frames.size(); ++row) {
    const Frame& f = frames[row];
    ASSERT_EQ(f.frame_number, take.first_frame + static_cast<std::int64_t>(row));
    ASSERT_EQ(f.positions.size(), 12u);
    for (int k = 0; k < 12; ++k) {
      const float expected = take.positions(static_cast<std::int64_t>(row), k);
      if (std::isnan(expected)) EXPECT_TRUE(std::isnan(f.positions[k]));
      else EXPECT_EQ(f.positions[k], expected) << row << " " << k;
    }
    ASSERT_EQ(f.analog.size(), 1u);
    EXPECT_EQ(f.analog[0].first_sample, 2 * row);
    EXPECT_EQ(f.analog[0].samples[1], take.analog[0].samples[2 * row + 1]);
    ASSERT_EQ(f.timecodes.size(), 1u);
    EXPECT_GT(f.received_ns, 0);
  }
  const SourceStatus status = client.status();
  EXPECT_EQ(status.frames_received, frames.size());
  EXPECT_EQ(status.frames_dropped, 0u);
  EXPECT_GE(status.latency_ms, 0.0);
  EXPECT_FALSE(client.StopCapture() && tracker.capturing());
  client.Stop();
  EXPECT_EQ(client.status().state, SourceState::kFinished);
}

TEST(QtmClient, DropFaultShowsAsFrameGaps) {
  TrackerFaults faults;
  faults.drop = 0.2;
  faults.seed = test::Seed();
  const core::Take take = MakeTake(300, 300.0, 2);
  EmulatedTracker tracker({take}, TrackerOptions(faults));
  tracker.Start();
  QtmClient client(ClientOptions(tracker.port()));
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return client.status().state == SourceState::kStreaming; }));
  ASSERT_TRUE(client.StartCapture());
  std::vector<SourceEvent> events;
  const std::vector<Frame> frames = CollectCapture(client, events, 5000ms);
  const std::uint64_t dropped = tracker.frames_dropped();
  EXPECT_NEAR(static_cast<double>(dropped), 0.2 * 300, 30);  // binomial, σ ≈ 7
  EXPECT_EQ(frames.size() + dropped, 300u);
  // Gaps are only seen between received frames: drops at either end are invisible.
  const std::uint64_t gaps = client.stats().frame_gaps;
  EXPECT_LE(gaps, dropped);
  EXPECT_GE(gaps + 10, dropped);
  EXPECT_EQ(client.status().frames_dropped, gaps);
  for (std::size_t i = 1; i < frames.size(); ++i) EXPECT_GT(frames[i].frame_number, frames[i - 1].frame_number);
}

TEST(QtmClient, ReconnectsAfterTheTrackerDropsTheConnection) {
  TrackerFaults faults;
  faults.disconnect_after_s = 0.4;
  const core::Take take = MakeTake(150, 100.0, 3);
  EmulatedTracker tracker({take}, TrackerOptions(faults));
  tracker.Start();
  QtmClient client(ClientOptions(tracker.port()));
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return client.status().state == SourceState::kStreaming; }));
  ASSERT_TRUE(tracker.StartCapture());
  std::vector<SourceEvent> events;
  std::vector<Frame> frames;
  bool saw_disconnected = false;
  const auto deadline = std::chrono::steady_clock::now() + 4000ms;
  while (std::chrono::steady_clock::now() < deadline && !tracker.WaitUntilFinished(0ms)) {
    if (auto frame = client.NextFrame(5ms)) frames.push_back(std::move(*frame));
    saw_disconnected = saw_disconnected || client.status().state == SourceState::kDisconnected;
    for (auto& e : client.TakeEvents()) events.push_back(e);
  }
  while (auto frame = client.NextFrame(50ms)) frames.push_back(std::move(*frame));
  for (auto& e : client.TakeEvents()) events.push_back(e);
  EXPECT_TRUE(saw_disconnected);
  EXPECT_TRUE(HasEvent(events, SourceEvent::Kind::kConnectionLost));
  EXPECT_TRUE(HasEvent(events, SourceEvent::Kind::kReconnected));
  EXPECT_GE(client.stats().connections, 2u);
  EXPECT_GT(client.stats().frame_gaps, 0u);  // frames passed while reconnecting
  ASSERT_GT(frames.size(), 20u);
  for (std::size_t i = 1; i < frames.size(); ++i) EXPECT_GT(frames[i].frame_number, frames[i - 1].frame_number);
  EXPECT_LT(frames.size() + client.stats().frame_gaps, 151u);
}

TEST(QtmClient, UnlabelledStreamAndQueueOverflow) {
  // Tracks without identity: the tracker sends them as unidentified markers (3DNoLabels).
  core::Take take = MakeTake(60, 200.0, 4);
  take.metadata["labelling"] = "unlabelled";
  EmulatedTracker tracker({take}, TrackerOptions());
  tracker.Start();
  QtmClientOptions options = ClientOptions(tracker.port());
  options.unlabelled = true;
  options.queue_capacity = 10;
  QtmClient client(options);
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return client.status().state == SourceState::kStreaming; }));
  EXPECT_TRUE(client.description().unlabelled);
  EXPECT_TRUE(client.description().marker_names.empty());
  ASSERT_TRUE(client.StartCapture());
  ASSERT_TRUE(tracker.WaitUntilFinished(5000ms));
  ASSERT_TRUE(WaitFor([&] { return client.status().frames_received == 60; }, 2000ms));
  EXPECT_EQ(client.stats().queue_drops, 50u);  // the consumer never read: only the newest 10 stay
  std::vector<Frame> frames;
  while (auto f = client.NextFrame(10ms)) frames.push_back(std::move(*f));
  ASSERT_EQ(frames.size(), 10u);
  EXPECT_EQ(frames.back().frame_number, 60u);
  const std::int64_t row = 59;
  const std::size_t present = row % 7 == 2 ? 3 : 4;
  ASSERT_EQ(frames.back().unlabelled.size(), present);
  EXPECT_EQ(frames.back().unlabelled[0].id, 1u);
  EXPECT_EQ(frames.back().unlabelled[0].x, take.positions(row, 0));
  EXPECT_TRUE(frames.back().positions.empty());
}

// Over UDP the values, numbering and counters are those of the TCP stream.
TEST(QtmClient, UdpStreamDeliversEveryFrameOfTheTake) {
  const core::Take take = MakeTake(300, 200.0, 11);
  EmulatedTracker tracker({take}, TrackerOptions());
  tracker.Start();
  QtmClientOptions options = ClientOptions(tracker.port());
  options.udp = true;
  QtmClient client(options);
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return client.status().state == SourceState::kStreaming; }));
  EXPECT_NE(client.stats().udp_port, 0u);
  EXPECT_NE(client.status().message.find("UDP:"), std::string::npos) << client.status().message;
  ASSERT_TRUE(client.StartCapture());
  std::vector<SourceEvent> events;
  std::vector<Frame> frames;
  double rate_hz = 0.0;
  const auto started = std::chrono::steady_clock::now();
  const auto deadline = started + 6000ms;
  while (std::chrono::steady_clock::now() < deadline && !HasEvent(events, SourceEvent::Kind::kCaptureStopped)) {
    if (auto frame = client.NextFrame(20ms)) frames.push_back(std::move(*frame));
    for (auto& e : client.TakeEvents()) events.push_back(e);
    // Well into the 1.5 s capture, the tracker's last second holds `rate` frames (counted on the
    // tracker's timestamps, so however late this loop reads them).
    if (rate_hz == 0.0 && frames.size() >= 260) rate_hz = client.status().rate_hz;
  }
  while (auto frame = client.NextFrame(50ms)) frames.push_back(std::move(*frame));
  EXPECT_EQ(rate_hz, 200.0);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(take.frame_count()));
  for (std::size_t row = 0; row < frames.size(); ++row) {
    const Frame& f = frames[row];
    ASSERT_EQ(f.frame_number, take.first_frame + static_cast<std::int64_t>(row));
    ASSERT_EQ(f.positions.size(), 12u);
    for (int k = 0; k < 12; ++k) {
      const float expected = take.positions(static_cast<std::int64_t>(row), k);
      if (std::isnan(expected)) EXPECT_TRUE(std::isnan(f.positions[k]));
      else EXPECT_EQ(f.positions[k], expected) << row << " " << k;
    }
    ASSERT_EQ(f.residuals.size(), 4u);
    ASSERT_EQ(f.analog.size(), 1u);
    EXPECT_EQ(f.analog[0].first_sample, 2 * row);
    EXPECT_EQ(f.analog[0].samples[1], take.analog[0].samples[2 * row + 1]);
    ASSERT_EQ(f.timecodes.size(), 1u);
  }
  const QtmClient::Stats stats = client.stats();
  EXPECT_EQ(stats.udp_datagrams, frames.size());
  EXPECT_EQ(stats.udp_malformed + stats.udp_oversized + stats.udp_late, 0u);
  EXPECT_EQ(client.status().frames_received, frames.size());
  EXPECT_EQ(client.status().frames_dropped, 0u);
  client.Stop();
  EXPECT_EQ(client.stats().udp_port, 0u);
}

TEST(QtmClient, UdpLossShowsAsFrameGaps) {
  TrackerFaults faults;
  faults.drop = 0.2;
  faults.seed = test::Seed() + 2;
  const core::Take take = MakeTake(300, 300.0, 12);
  EmulatedTracker tracker({take}, TrackerOptions(faults));
  tracker.Start();
  QtmClientOptions options = ClientOptions(tracker.port());
  options.udp = true;
  QtmClient client(options);
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return client.status().state == SourceState::kStreaming; }));
  ASSERT_TRUE(client.StartCapture());
  std::vector<SourceEvent> events;
  const std::vector<Frame> frames = CollectCapture(client, events, 5000ms);
  const std::uint64_t dropped = tracker.frames_dropped();
  EXPECT_EQ(frames.size() + dropped, 300u);
  const std::uint64_t gaps = client.stats().frame_gaps;
  EXPECT_LE(gaps, dropped);
  EXPECT_GE(gaps + 10, dropped);
  EXPECT_EQ(client.status().frames_dropped, gaps);
  for (std::size_t i = 1; i < frames.size(); ++i) EXPECT_GT(frames[i].frame_number, frames[i - 1].frame_number);
}

// Datagrams from anyone to the client's UDP port: the bad ones are counted and dropped, the
// connection and the stream go on.
TEST(QtmClient, GarbageDatagramsAreCountedAndIgnored) {
  CapturedLog log;
  const core::Take take = MakeTake(60, 200.0, 13);
  EmulatedTracker tracker({take}, TrackerOptions());
  tracker.Start();
  QtmClientOptions options = ClientOptions(tracker.port());
  options.udp = true;
  options.udp_max_datagram_bytes = 1024;
  QtmClient client(options);
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return client.status().state == SourceState::kStreaming; }));
  const std::uint16_t port = client.stats().udp_port;
  ASSERT_NE(port, 0u);

  const int sender = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(sender, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(port);
  auto send = [&](const std::string& bytes) {
    ASSERT_EQ(::sendto(sender, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof(to)),
              static_cast<ssize_t>(bytes.size()));
  };
  Frame frame;
  frame.frame_number = 7;
  frame.positions.assign(12, 1.0f);
  frame.residuals.assign(4, 0.5f);
  const ComponentType res[] = {ComponentType::k3dRes};
  const std::string good = EncodeDataPacket(frame, res);
  auto rng = test::Rng(test::Seed());
  std::string noise(300, '\0');
  for (char& c : noise) c = static_cast<char>(rng());
  std::string lying = good;
  lying[0] = '\x7f';  // size field says more than the datagram holds
  std::string truncated = good.substr(0, good.size() - 5);
  truncated[0] = static_cast<char>(truncated.size());  // consistent header, component cut short
  send(noise);
  send(std::string(3, 'x'));                    // shorter than a header
  send(lying);
  send(truncated);
  send(EncodeCommand("Version set to 1.28"));  // a well-formed packet, but not Data
  send(std::string(2000, '\0'));               // over the 1024-byte cap
  send(std::string());                          // empty datagram
  ASSERT_TRUE(WaitFor([&] { return client.stats().udp_datagrams == 7; }, 2000ms));
  QtmClient::Stats stats = client.stats();
  EXPECT_EQ(stats.udp_malformed, 6u);
  EXPECT_EQ(stats.udp_oversized, 1u);
  EXPECT_FALSE(client.NextFrame(1ms).has_value());
  EXPECT_NE(log.text().find("dropping a UDP"), std::string::npos);

  // The stream is untouched: every frame of a capture arrives.
  ASSERT_TRUE(client.StartCapture());
  std::vector<SourceEvent> events;
  const std::vector<Frame> frames = CollectCapture(client, events, 5000ms);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(take.frame_count()));
  EXPECT_EQ(frames.back().frame_number, take.first_frame + 59);
  // A stale or duplicated datagram (number not above the last) is dropped to keep the order.
  frame.frame_number = static_cast<std::uint32_t>(frames.back().frame_number - 3);
  send(EncodeDataPacket(frame, res));
  ASSERT_TRUE(WaitFor([&] { return client.stats().udp_late == 1; }, 2000ms));
  EXPECT_FALSE(client.NextFrame(20ms).has_value());
  stats = client.stats();
  EXPECT_EQ(stats.connections, 1u);
  EXPECT_EQ(stats.protocol_errors, 0u);
  EXPECT_EQ(client.status().state, SourceState::kStreaming);
  EXPECT_EQ(client.status().frames_dropped, 0u);
  ::close(sender);
  client.Stop();
}

}  // namespace
}  // namespace facecap::acq::qtm

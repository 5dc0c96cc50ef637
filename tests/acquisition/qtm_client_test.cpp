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
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include "acquisition/qtm/protocol.h"
#include "acquisition/qtm/qtm_client.h"
#include "acquisition/qtm/tracker_server.h"
#include "tests/acquisition/fake_qtm_server.h"
#include "core/error.h"
#include "core/log.h"
#include "tests/test_support.h"

namespace facecap::acq::qtm {
namespace {

using namespace std::chrono_literals;

core::Take MakeTake(std::int64_t frames, double rate_hz, std::uint64_t salt) {
  core::Take take({"LEar", "REar", "8.1", "8.2"}, frames, rate_hz);
  auto rng = test::Rng(salt);
  std::uniform_real_distribution<float> coord(-300, 300);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < 4; ++m) {
      if (m == 3 && f % 7 == 2) continue;
      take.Position(f, m) = Eigen::Vector3f(coord(rng), coord(rng), coord(rng));
      take.residuals(f, m) = 0.3f;
      take.flags(f, m) = core::kMeasured;
    }
  core::AnalogChannel sync{"sync", "V", "", 2 * rate_hz, {}, 1.0, 0.0};
  for (std::int64_t s = 0; s < 2 * frames; ++s) sync.samples.push_back(static_cast<float>(s % 5));
  take.analog.push_back(sync);
  return take;
}

QtmClientOptions ClientOptions(std::uint16_t port) {
  QtmClientOptions options;
  options.port = port;
  options.initial_backoff = 50ms;
  options.max_backoff = 200ms;
  options.command_timeout = 1000ms;
  return options;
}

EmulatedTrackerOptions TrackerOptions(TrackerFaults faults = {}) {
  EmulatedTrackerOptions options;
  options.port = 0;
  options.autostart = false;
  options.faults = faults;
  return options;
}

template <typename Pred>
bool WaitFor(Pred pred, std::chrono::milliseconds timeout = 5000ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

bool HasEvent(const std::vector<SourceEvent>& events, SourceEvent::Kind kind) {
  for (const auto& e : events)
    if (e.kind == kind) return true;
  return false;
}

// Collects frames until CaptureStopped arrives (or the timeout), keeping the events.
std::vector<Frame> CollectCapture(QtmClient& client, std::vector<SourceEvent>& events, std::chrono::milliseconds timeout) {
  std::vector<Frame> frames;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto frame = client.NextFrame(20ms)) frames.push_back(std::move(*frame));
    for (auto& e : client.TakeEvents()) events.push_back(e);
    if (HasEvent(events, SourceEvent::Kind::kCaptureStopped)) {
      while (auto frame = client.NextFrame(50ms)) frames.push_back(std::move(*frame));
      break;
    }
  }
  return frames;
}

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
  const core::Take take = MakeTake(60, 200.0, 4);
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

using test::FakeServer;

class CapturedLog {
 public:
  CapturedLog() : sink_(std::make_shared<spdlog::sinks::ostream_sink_mt>(stream_)) { Log().sinks().push_back(sink_); }
  ~CapturedLog() {
    auto& sinks = Log().sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  std::string text() {
    Log().flush();
    return stream_.str();
  }

 private:
  std::ostringstream stream_;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink_;
};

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
    // Well into the 1.5 s capture, the last second holds `rate` frames.
    if (rate_hz == 0.0 && frames.size() >= 260) rate_hz = client.status().rate_hz;
  }
  while (auto frame = client.NextFrame(50ms)) frames.push_back(std::move(*frame));
  EXPECT_NEAR(rate_hz, 200.0, 20.0);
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

void ExpectProtocolErrorsSurvived(FakeServer& server, CapturedLog& log) {
  QtmClient client(ClientOptions(server.port()));
  client.Start();
  EXPECT_TRUE(WaitFor([&] { return client.stats().protocol_errors >= 2; }, 5000ms));
  EXPECT_NE(client.status().state, SourceState::kStreaming);
  EXPECT_FALSE(client.NextFrame(1ms).has_value());
  client.Stop();
  EXPECT_GE(server.connections(), 2);
  EXPECT_NE(log.text().find("malformed"), std::string::npos);
}

TEST(QtmClient, LyingPacketSizeIsALoggedDisconnect) {
  CapturedLog log;
  FakeServer server([](int fd) {
    SendAll(fd, EncodeCommand("QTM RT Interface connected."), 1000);
    SendAll(fd, std::string("\xff\xff\xff\x7f\x01\0\0\0", 8), 1000);  // 2 GiB "packet"
    std::this_thread::sleep_for(200ms);
  });
  ExpectProtocolErrorsSurvived(server, log);
}

TEST(QtmClient, GarbageXmlIsALoggedDisconnect) {
  CapturedLog log;
  FakeServer server([](int fd) {
    FakeServer::Handshake(fd, "<QTM_Parameters_Ver_1.28><The_3D><Labels>99999999</Labels></The_3D>");
    std::this_thread::sleep_for(200ms);
  });
  ExpectProtocolErrorsSurvived(server, log);
}

TEST(QtmClient, TruncatedComponentIsALoggedDisconnect) {
  CapturedLog log;
  FakeServer server([](int fd) {
    StreamDescription d;
    d.rate_hz = 60;
    d.marker_names = {"a"};
    FakeServer::Handshake(fd, "<QTM_Parameters_Ver_1.28><General><Frequency>60</Frequency></General></QTM_Parameters_Ver_1.28>");
    Frame frame;
    frame.positions = {1, 2, 3};
    const ComponentType c[] = {ComponentType::k3d};
    std::string packet = EncodeDataPacket(frame, c);
    packet[24] = '\x7f';  // component size far beyond the packet
    SendAll(fd, packet, 1000);
    std::this_thread::sleep_for(200ms);
  });
  ExpectProtocolErrorsSurvived(server, log);
}

TEST(QtmClient, CorruptFaultNeverCrashes) {
  TrackerFaults faults;
  faults.corrupt = 0.05;
  faults.seed = test::Seed() + 1;
  EmulatedTrackerOptions options = TrackerOptions(faults);
  options.autostart = true;
  options.loop = true;
  options.pause_between_takes_s = 0.05;
  EmulatedTracker tracker({MakeTake(100, 200.0, 5)}, options);
  tracker.Start();
  QtmClient client(ClientOptions(tracker.port()));
  client.Start();
  // Frames keep coming through the corruption: waited for by count, with a generous guard.
  std::uint64_t frames = 0;
  EXPECT_TRUE(WaitFor([&] {
    if (client.NextFrame(10ms)) ++frames;
    return frames > 50u;
  }, 30000ms)) << frames << " frames";
  client.Stop();
}

// Over UDP a corrupt datagram costs one frame, never the connection.
TEST(QtmClient, CorruptFaultOverUdpKeepsTheConnection) {
  TrackerFaults faults;
  faults.corrupt = 0.05;
  faults.seed = test::Seed() + 3;
  EmulatedTrackerOptions options = TrackerOptions(faults);
  options.autostart = true;
  options.loop = true;
  options.pause_between_takes_s = 0.05;
  EmulatedTracker tracker({MakeTake(100, 200.0, 14)}, options);
  tracker.Start();
  QtmClientOptions client_options = ClientOptions(tracker.port());
  client_options.udp = true;
  QtmClient client(client_options);
  client.Start();
  // Frames keep coming through the corruption: waited for by count, with a generous guard.
  std::uint64_t frames = 0;
  EXPECT_TRUE(WaitFor([&] {
    if (client.NextFrame(10ms)) ++frames;
    return frames > 200u;
  }, 30000ms)) << frames << " frames";
  EXPECT_EQ(client.stats().connections, 1u);
  EXPECT_EQ(client.stats().protocol_errors, 0u);
  client.Stop();
}

// A frame unlike what the parameters announced (an analog device with 2^32 − 1 channels and no
// samples, an unannounced device, the wrong label count) is dropped, counted and reported; the
// frames around it arrive.
TEST(QtmClient, MisshapenFramesAreDroppedCountedAndReported) {
  CapturedLog log;
  std::atomic<bool> done{false};
  FakeServer server([&](int fd) {
    if (!FakeServer::Handshake(fd, FakeServer::ParametersXml("60", 1, 2, "120"))) return;
    auto frame = [](std::uint32_t number, int markers) {
      Frame f;
      f.frame_number = number;
      f.timestamp_us = number * 16667;
      f.positions.assign(3 * static_cast<std::size_t>(markers), 1.5f);
      f.residuals.assign(static_cast<std::size_t>(markers), 0.2f);
      return f;
    };
    const std::vector<float> four = {1, 2, 3, 4};
    SendAll(fd, test::DataPacketWithAnalog(frame(1, 1), 1, 2, 2, four), 1000);
    SendAll(fd, test::DataPacketWithAnalog(frame(2, 1), 1, 0xffffffffu, 0, {}), 1000);  // 2^32 − 1 channels
    SendAll(fd, test::DataPacketWithAnalog(frame(3, 1), 1, 2, 2, four), 1000);
    SendAll(fd, test::DataPacketWithAnalog(frame(4, 1), 7, 2, 2, four), 1000);  // never announced
    SendAll(fd, test::DataPacketWithAnalog(frame(5, 2), 1, 2, 2, four), 1000);  // 2 markers, 1 label
    SendAll(fd, test::DataPacketWithAnalog(frame(6, 1), 1, 2, 100000, std::vector<float>(200000, 0.5f)), 1000);
    SendAll(fd, test::DataPacketWithAnalog(frame(7, 1), 1, 2, 2, four), 1000);
    while (!done) std::this_thread::sleep_for(5ms);
  });
  struct Finish {
    std::atomic<bool>& done;
    ~Finish() { done = true; }  // before the server joins its thread, however the test ends
  } finish{done};
  QtmClient client(ClientOptions(server.port()));
  client.Start();
  ASSERT_TRUE(WaitFor([&] { return client.stats().shape_mismatches == 4 && client.status().frames_received == 3; }))
      << client.stats().shape_mismatches << " " << client.status().frames_received;
  std::vector<std::uint32_t> numbers;
  while (auto f = client.NextFrame(10ms)) {
    numbers.push_back(f->frame_number);
    ASSERT_EQ(f->analog.size(), 1u);
    EXPECT_EQ(f->analog[0].samples, (std::vector<float>{1, 2, 3, 4}));
  }
  EXPECT_EQ(numbers, (std::vector<std::uint32_t>{1, 3, 7}));
  const std::vector<SourceEvent> events = client.TakeEvents();
  std::vector<std::string> reported;
  for (const auto& e : events)
    if (e.kind == SourceEvent::Kind::kOther) reported.push_back(e.text);
  ASSERT_EQ(reported.size(), 3u);  // the 1st, 2nd and 4th of them (rate-limited)
  EXPECT_NE(reported[0].find("analog device 1 sent 4294967295 channels, the stream announced 2"), std::string::npos)
      << reported[0];
  EXPECT_NE(reported[1].find("analog device 7 was not announced"), std::string::npos) << reported[1];
  EXPECT_NE(reported[2].find("samples per channel"), std::string::npos) << reported[2];
  EXPECT_EQ(client.stats().connections, 1u);  // misshapen frames cost themselves, not the connection
  EXPECT_EQ(client.status().frames_dropped, 4u);  // the gaps they left in the numbering (2, 4, 5, 6)
  EXPECT_NE(log.text().find("unlike the announced stream"), std::string::npos);
  client.Stop();
}

// Parameters facecap cannot record are refused at the handshake, with the reason in
// status().refused (what `facecap record` reports), and the client keeps retrying.
TEST(QtmClient, UnrecordableParametersAreRefusedWithTheReason) {
  struct Case {
    std::string xml, names;
  };
  const std::vector<Case> cases = {
      {FakeServer::ParametersXml("1e300", 1), "General/Frequency = '1e300'"},
      {FakeServer::ParametersXml("60", 1, 2, "1e12"), "Analog/Device 1/Frequency = '1e12'"},
      {FakeServer::ParametersXml("60", 70000), "The_3D/Labels = 70000"},
  };
  for (const Case& c : cases) {
    CapturedLog log;
    FakeServer server([&](int fd) { FakeServer::Handshake(fd, c.xml); });
    QtmClient client(ClientOptions(server.port()));
    client.Start();
    ASSERT_TRUE(WaitFor([&] { return client.stats().protocol_errors >= 2; })) << c.names;
    const SourceStatus status = client.status();
    EXPECT_NE(status.state, SourceState::kStreaming);
    EXPECT_NE(status.refused.find(c.names), std::string::npos) << status.refused;
    EXPECT_NE(status.refused.find("cannot be recorded"), std::string::npos) << status.refused;
    EXPECT_EQ(status.last_error, status.refused);
    EXPECT_EQ(client.stats().connections, 0u);
    client.Stop();
  }
}

TEST(QtmClient, OptionsAndUrls) {
  const QtmClientOptions o = QtmClientOptions::FromUrl("qtm://lab-pc:1234?unlabelled=1&analog=0");
  EXPECT_EQ(o.host, "lab-pc");
  EXPECT_EQ(o.port, 1234);
  EXPECT_TRUE(o.unlabelled);
  EXPECT_FALSE(o.analog);
  EXPECT_EQ(QtmClientOptions::FromUrl("qtm://10.0.0.2").port, 22223);
  EXPECT_FALSE(QtmClientOptions::FromUrl("qtm://10.0.0.2").udp);
  EXPECT_TRUE(QtmClientOptions::FromUrl("qtm://10.0.0.2:22223?udp=1").udp);
  EXPECT_TRUE(QtmClientOptions::FromUrl("qtm://10.0.0.2?analog=0&udp").udp);
  EXPECT_FALSE(QtmClientOptions::FromUrl("qtm://10.0.0.2?udp=0").udp);
  for (const char* bad : {"qtm://", "http://x", "qtm://x:0", "qtm://x:70000", "qtm://x:12a", "qtm://x?colour=1"})
    EXPECT_THROW(QtmClientOptions::FromUrl(bad), OptionsError) << bad;
  QtmClientOptions options;
  options.queue_capacity = 0;
  EXPECT_THROW(options.Check(), OptionsError);
  options.queue_capacity = 1;
  options.udp_max_datagram_bytes = 10;
  EXPECT_THROW(options.Check(), OptionsError);
  options.udp_max_datagram_bytes = 65535;
  EXPECT_THROW(TrackerFaults::Parse("drop:1.5"), OptionsError);
  EXPECT_THROW(TrackerFaults::Parse("banana:1"), OptionsError);
  const TrackerFaults f = TrackerFaults::Parse("drop:0.1,disconnect-after:2,jitter-ms:3,corrupt:0.01,seed:7");
  EXPECT_EQ(f.drop, 0.1);
  EXPECT_EQ(f.disconnect_after_s, 2);
  EXPECT_EQ(f.jitter_ms, 3);
  EXPECT_EQ(f.seed, 7u);
  EXPECT_THROW(EmulatedTracker({}, {}), Error);
}

TEST(QtmClient, UnreachableTrackerKeepsRetryingWithoutBlocking) {
  QtmClientOptions options = ClientOptions(1);  // nothing listens on port 1
  options.initial_backoff = options.max_backoff = 600s;  // the next attempt is ten minutes away
  QtmClient client(options);
  client.Start();
  EXPECT_TRUE(WaitFor([&] { return client.status().state == SourceState::kDisconnected; }, 30000ms));
  EXPECT_FALSE(client.StartCapture());
  const auto before = std::chrono::steady_clock::now();
  client.Stop();
  // Stop interrupts the backoff: one that waited it out would take 600 s.
  EXPECT_LT(std::chrono::steady_clock::now() - before, 60s);
}

}  // namespace
}  // namespace facecap::acq::qtm

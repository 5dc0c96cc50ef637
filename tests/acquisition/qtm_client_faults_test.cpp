// The QTM client against trackers and networks that misbehave: lying packet sizes, garbage XML,
// truncated components, corrupted streams over TCP and UDP, frames unlike the announced shape,
// parameters that cannot be recorded, bad options and URLs, and a tracker that is not there.
#include <chrono>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "acquisition/qtm/protocol.h"
#include "acquisition/qtm/qtm_client.h"
#include "acquisition/qtm/tracker_server.h"
#include "core/error.h"
#include "tests/acquisition/fake_qtm_server.h"
#include "tests/acquisition/qtm_client_support.h"
#include "tests/test_support.h"

namespace facecap::acq::qtm {
namespace {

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

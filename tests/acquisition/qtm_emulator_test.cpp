// The emulated tracker as QTM RT clients see it, checked against the RT protocol documentation
// with a raw client (tests/acquisition/qtm_raw_client.h): many clients and a client that never
// reads, AnalogSingle and analog channel selection, the commands QTM answers, settings packets,
// event order, TakeControl passwords, timecode parameters, broadcast discovery and unlabelled
// serving. Every wait is bounded by events (a packet arriving, a counter moving), not by sleeps.
#include <arpa/inet.h>
#include <ifaddrs.h>

#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "acquisition/qtm/protocol.h"
#include "acquisition/qtm/tracker_server.h"
#include "sim/simulator.h"
#include "tests/acquisition/qtm_raw_client.h"
#include "tests/test_support.h"

namespace facecap::acq::qtm {
namespace {

using namespace raw;
using namespace std::chrono_literals;

// 3 labelled markers at 100 Hz; a0..a2 at 200 Hz (2 samples per frame), b0, b1 at 50 Hz (a
// sample every other frame).
core::Take AnalogTake(std::int64_t frames = 40) {
  // Devices are numbered by ascending rate: device 1 = b0, b1 (50 Hz, stream channels 1–2),
  // device 2 = a0..a2 (200 Hz, stream channels 3–5).
  core::Take take({"LEar", "REar", "Chin"}, frames, 100.0);
  take.first_frame = 1;
  auto rng = test::Rng(17);
  std::uniform_real_distribution<float> coord(-300, 300);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < 3; ++m) {
      take.Position(f, m) = Eigen::Vector3f(coord(rng), coord(rng), coord(rng));
      take.flags(f, m) = core::kMeasured;
    }
  for (const char* name : {"a0", "a1", "a2"}) {
    core::AnalogChannel channel{name, "V", "", 200.0, {}, 1.0, 0.0};
    for (std::int64_t s = 0; s < 2 * frames; ++s) channel.samples.push_back(coord(rng) / 100);
    take.analog.push_back(channel);
  }
  for (const char* name : {"b0", "b1"}) {
    core::AnalogChannel channel{name, "V", "", 50.0, {}, 1.0, 0.0};
    for (std::int64_t s = 0; s < frames / 2; ++s) channel.samples.push_back(coord(rng) / 100);
    take.analog.push_back(channel);
  }
  return take;
}

EmulatedTrackerOptions Options() {
  EmulatedTrackerOptions options;
  options.port = 0;
  options.autostart = false;
  options.pause_between_takes_s = 0;
  return options;
}

// A raw client past the greeting and `Version 1.28`.
std::unique_ptr<RawClient> Connect(std::uint16_t port) {
  auto client = std::make_unique<RawClient>(port);
  client->set_timeout(10s);  // generous: a busy machine may be slow, never wrong
  EXPECT_TRUE(client->connected());
  EXPECT_EQ(client->Read().text(), "QTM RT Interface connected.");
  EXPECT_EQ(client->Command("Version 1.28").text(), "Version set to 1.28");
  return client;
}

std::uint8_t EventOf(const RawPacket& packet) { return packet.type == 6 && packet.payload.size() == 1 ? packet.payload[0] : 0; }

// One Data packet's components: type → payload (after the 8-byte component header).
std::vector<std::pair<std::uint32_t, std::string>> Components(const RawPacket& data) {
  std::vector<std::pair<std::uint32_t, std::string>> out;
  const std::uint32_t count = U32(data.payload, 12);
  std::size_t at = 16;
  for (std::uint32_t c = 0; c < count && at + 8 <= data.payload.size(); ++c) {
    const std::uint32_t size = U32(data.payload, at);
    out.emplace_back(U32(data.payload, at + 4), data.payload.substr(at + 8, size - 8));
    at += size;
  }
  return out;
}

// Reads until a packet satisfies `stop` (returned) or the stream ends; keeps what came before.
RawPacket ReadUntil(RawClient& client, const std::function<bool(const RawPacket&)>& stop, std::vector<RawPacket>* before) {
  for (int i = 0; i < 1000000; ++i) {
    RawPacket packet = client.Read();
    if (packet.type == 99 || stop(packet)) return packet;
    if (before) before->push_back(std::move(packet));
  }
  return {};
}

TEST(QtmEmulator, TwelveClientsTheEleventhAndTwelfthGetQtmsRefusal) {
  EmulatedTracker tracker({AnalogTake()}, Options());
  tracker.Start();
  std::vector<std::unique_ptr<RawClient>> clients;
  for (int i = 0; i < 12; ++i) {
    auto client = std::make_unique<RawClient>(tracker.port());
    client->set_timeout(10s);
    ASSERT_TRUE(client->connected());
    const RawPacket first = client->Read();
    if (i < 10) {
      EXPECT_EQ(first.type, 1u) << i;
      EXPECT_EQ(first.text(), "QTM RT Interface connected.") << i;
      EXPECT_EQ(client->Command("Version 1.28").text(), "Version set to 1.28") << i;  // served, not just greeted
    } else {
      EXPECT_EQ(first.type, 0u) << i;
      EXPECT_EQ(first.text(), "Connection refused. Max number of clients reached.") << i;
      EXPECT_EQ(client->ReadBytes(1), "") << i;  // and closed
    }
    clients.push_back(std::move(client));
  }
  EXPECT_EQ(tracker.client_count(), 10);
}

TEST(QtmEmulator, TheClientLimitIsAnOption) {
  EmulatedTrackerOptions options = Options();
  options.max_clients = 2;
  EmulatedTracker tracker({AnalogTake()}, options);
  tracker.Start();
  auto a = Connect(tracker.port());
  auto b = Connect(tracker.port());
  RawClient c(tracker.port());
  EXPECT_EQ(c.Read().text(), "Connection refused. Max number of clients reached.");
  options.max_clients = 0;
  EXPECT_THROW(EmulatedTracker({AnalogTake()}, options), OptionsError);
}

// One client asks for a heavy stream and never reads; another measures its own stream. The
// reader gets every frame, consecutively numbered, and never falls more than two frame periods
// behind the tracker's clock (the tracker's own frames_served count, taken as each packet
// arrives), while the stalled client only loses its own frames.
TEST(QtmEmulator, AClientThatNeverReadsStallsNoOther) {
  // ~60 KB per frame (3.6 MB over the take): more than the silent client's socket buffers and its
  // 64 KiB queue hold, so its queue fills within the take.
  constexpr int kMarkers = 5000;
  std::vector<std::string> names;
  for (int m = 0; m < kMarkers; ++m) names.push_back("M" + std::to_string(m));
  core::Take take(names, 60, 10.0);  // 6 s at 10 Hz: a frame period of 100 ms
  take.first_frame = 1;
  for (std::int64_t f = 0; f < take.frame_count(); ++f)
    for (int m = 0; m < kMarkers; ++m) take.Position(f, m) = Eigen::Vector3f(f, m, 1.0f);
  EmulatedTrackerOptions options = Options();
  options.max_send_queue_bytes = 64u << 10;
  options.send_timeout_ms = 600000;  // the silent client stays connected the whole take
  EmulatedTracker tracker({take}, options);
  tracker.Start();

  // The silent client: a tiny receive buffer, a stream request, then it never reads again.
  const int silent_fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int small = 4096;
  ::setsockopt(silent_fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(tracker.port());
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(silent_fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  {
    std::string packet(8, '\0');
    const std::string text = "StreamFrames AllFrames 3D";
    const auto size = static_cast<std::uint32_t>(8 + text.size() + 1);
    for (int i = 0; i < 4; ++i) packet[i] = static_cast<char>(size >> (8 * i));
    packet[4] = 1;
    packet += text + std::string(1, '\0');
    ASSERT_EQ(::send(silent_fd, packet.data(), packet.size(), MSG_NOSIGNAL), static_cast<ssize_t>(packet.size()));
  }
  auto reader = Connect(tracker.port());
  reader->Send("StreamFrames AllFrames 3D");
  EXPECT_EQ(reader->Command("TakeControl").text(), "You are now master");
  EXPECT_EQ(reader->Command("Start").text(), "Starting measurement");
  std::vector<std::uint32_t> numbers;
  std::uint64_t worst_lag = 0;
  ReadUntil(*reader, [&](const RawPacket& p) {
    if (p.type == 3) {
      numbers.push_back(U32(p.payload, 8));
      // The tracker's clock has sent frames_served frames; this is frame numbers.back().
      const std::uint64_t served = tracker.frames_served();
      worst_lag = std::max<std::uint64_t>(worst_lag, served - std::min<std::uint64_t>(served, numbers.size()));
    }
    return EventOf(p) == 4;
  }, nullptr);
  ASSERT_EQ(numbers.size(), 60u);
  for (std::size_t i = 0; i < numbers.size(); ++i) ASSERT_EQ(numbers[i], i + 1) << "no gap in the reader's stream";
  EXPECT_LE(worst_lag, 2u) << "the reader fell behind the tracker's clock";
  EXPECT_GT(tracker.frames_dropped_behind(), 0u) << "the silent client's queue filled (it lost its own frames)";
  EXPECT_EQ(tracker.client_count(), 2);  // the silent client is still connected
  ::close(silent_fd);
}

TEST(QtmEmulator, AnalogChannelSelectionAndAnalogSingleCarryTheServedFile) {
  const core::Take take = AnalogTake();
  EmulatedTracker tracker({take}, Options());
  tracker.Start();
  auto client = Connect(tracker.port());
  for (const char* bad : {"GetCurrentFrame Analog:0", "GetCurrentFrame Analog:3-1", "GetCurrentFrame AnalogSingle:x"})
    EXPECT_EQ(client->Command(bad).text(), "Parse Error") << bad;
  client->Send("StreamFrames AllFrames Analog:2,4 AnalogSingle:1,5");
  EXPECT_EQ(client->Command("TakeControl").text(), "You are now master");
  EXPECT_EQ(client->Command("Start").text(), "Starting measurement");
  std::vector<RawPacket> packets;
  ReadUntil(*client, [](const RawPacket& p) { return EventOf(p) == 4; }, &packets);
  const auto a = [&](int channel, std::int64_t s) { return take.analog[static_cast<std::size_t>(channel)].samples[static_cast<std::size_t>(s)]; };
  int frames = 0;
  for (const RawPacket& p : packets) {
    if (p.type != 3) continue;
    const std::int64_t k = static_cast<std::int64_t>(U32(p.payload, 8)) - take.first_frame;
    ++frames;
    std::optional<std::string> analog, single;
    for (auto& [type, body] : Components(p)) {
      if (type == 3) analog = body;
      if (type == 13) single = body;
    }
    // Analog:2,4 — channel 2 is b1 (device 1, only on frames where a 50 Hz sample falls), channel
    // 4 is a1 (device 2, two samples every frame).
    ASSERT_TRUE(analog) << k;
    const bool b_sample = (k + 1) / 2 > k / 2;
    ASSERT_EQ(U32(*analog, 0), b_sample ? 2u : 1u) << k;
    std::size_t at = 4;
    if (b_sample) {
      EXPECT_EQ(U32(*analog, at), 1u);       // device id
      EXPECT_EQ(U32(*analog, at + 4), 1u);   // one channel
      EXPECT_EQ(U32(*analog, at + 8), 1u);   // one sample
      EXPECT_EQ(U32(*analog, at + 12), static_cast<std::uint32_t>(k / 2));  // its sample number
      EXPECT_EQ(Bits(F32(*analog, at + 16)), Bits(a(4, k / 2)));
      at += 20;
    }
    EXPECT_EQ(U32(*analog, at), 2u);
    EXPECT_EQ(U32(*analog, at + 4), 1u);
    EXPECT_EQ(U32(*analog, at + 8), 2u);
    EXPECT_EQ(U32(*analog, at + 12), static_cast<std::uint32_t>(2 * k));
    EXPECT_EQ(Bits(F32(*analog, at + 16)), Bits(a(1, 2 * k)));
    EXPECT_EQ(Bits(F32(*analog, at + 20)), Bits(a(1, 2 * k + 1)));
    // AnalogSingle:1,5 — every device every frame: the latest sample of b0 (NaN before its
    // first) and of a2.
    ASSERT_TRUE(single) << k;
    ASSERT_EQ(U32(*single, 0), 2u);
    EXPECT_EQ(U32(*single, 4), 1u);
    EXPECT_EQ(U32(*single, 8), 1u);
    const std::int64_t latest_b = (k + 1) / 2 - 1;
    if (latest_b < 0) EXPECT_TRUE(std::isnan(F32(*single, 12)));
    else EXPECT_EQ(Bits(F32(*single, 12)), Bits(a(3, latest_b)));
    EXPECT_EQ(U32(*single, 16), 2u);
    EXPECT_EQ(U32(*single, 20), 1u);
    EXPECT_EQ(Bits(F32(*single, 24)), Bits(a(2, 2 * k + 1)));
  }
  EXPECT_EQ(frames, take.frame_count());
}

TEST(QtmEmulator, CommandsQtmAnswersGetQtmsReplies) {
  EmulatedTracker tracker({AnalogTake()}, Options());
  tracker.Start();
  auto client = Connect(tracker.port());
  EXPECT_EQ(client->Command("CheckLicense ABC-123").text(), "License pass");
  EXPECT_EQ(client->Command("GetCaptureQTM").text(), "Error sending QTM file");
  EXPECT_EQ(client->Command("Calibrate").text(), "You must be master to issue this command");
  EXPECT_EQ(client->Command("Load take1").text(), "You must be master to issue this command");
  EXPECT_EQ(client->Command("TakeControl").text(), "You are now master");
  EXPECT_EQ(client->Command("TakeControl").text(), "You are already master");
  EXPECT_EQ(client->Command("Load").text(), "Missing file name");
  EXPECT_EQ(client->Command("Load \"take1\"").text(), "Failed to load measurement");
  EXPECT_EQ(client->Command("LoadProject C:\\Projects\\Face").text(), "Failed to load project");
  EXPECT_EQ(client->Command("Reprocess").text(), "No file open");

  // Calibrate: the reply, CalibrationStarted, the calibration XML, CalibrationStopped.
  const RawPacket reply = client->Command("Calibrate");
  EXPECT_EQ(reply.type, 1u);
  EXPECT_EQ(reply.text(), "Starting calibration");
  EXPECT_EQ(EventOf(client->Read()), 6);
  const RawPacket xml = client->Read();
  ASSERT_EQ(xml.type, 2u);
  EXPECT_EQ(EventOf(client->Read()), 7);
  for (const RawPacket& packet : {xml, client->Command("GetParameters Calibration")}) {
    ASSERT_EQ(packet.type, 2u);
    tinyxml2::XMLDocument doc;
    ASSERT_EQ(doc.Parse(packet.text().c_str()), tinyxml2::XML_SUCCESS);
    const auto* calibration = doc.RootElement()->FirstChildElement("calibration");
    ASSERT_NE(calibration, nullptr);
    EXPECT_STREQ(calibration->Attribute("calibrated"), "true");
    EXPECT_STREQ(calibration->Attribute("type"), "regular");
    EXPECT_NE(calibration->FirstChildElement("results")->Attribute("std-dev"), nullptr);
    int cameras = 0;
    for (auto* camera = calibration->FirstChildElement("cameras")->FirstChildElement("camera"); camera;
         camera = camera->NextSiblingElement("camera")) {
      ++cameras;
      for (const char* child : {"fov_marker", "fov_marker_max", "fov_video", "fov_video_max", "transform", "intrinsic"})
        EXPECT_NE(camera->FirstChildElement(child), nullptr) << child;
      EXPECT_NE(camera->FirstChildElement("intrinsic")->Attribute("focalLengthU"), nullptr);
    }
    EXPECT_EQ(cameras, 5);
  }
  EXPECT_EQ(client->Command("Calibrate sideways").text(), "Parse Error");
}

TEST(QtmEmulator, SettingsPacketsAreHonouredOrRefusedInQtmsWords) {
  const core::Take take = AnalogTake(40);
  EmulatedTracker tracker({take}, Options());
  tracker.Start();
  auto client = Connect(tracker.port());
  const std::string frequency = "<QTM_Settings><General><Frequency>50</Frequency></General></QTM_Settings>";
  client->SendPacket(2, frequency);
  EXPECT_EQ(client->ReadNonData().text(), "You must be master to issue this command");
  EXPECT_EQ(client->Command("TakeControl").text(), "You are now master");
  client->SendPacket(2, frequency);
  EXPECT_EQ(client->ReadNonData().text(), "Setting parameters succeeded");
  EXPECT_EQ(EventOf(client->Read()), 11);  // CameraSettingsChanged
  client->SendPacket(2, "<QTM_Settings><The_3D><Label><Name>A</Name></Label><Label><Name>B</Name></Label>"
                        "<Label><Name>C</Name></Label></The_3D></QTM_Settings>");
  EXPECT_EQ(client->ReadNonData().text(), "Setting parameters succeeded");
  EXPECT_EQ(EventOf(client->Read()), 11);
  for (const char* refused : {"<QTM_Settings><General><Capture_Time>5</Capture_Time></General></QTM_Settings>",
                              "<QTM_Settings><The_3D><Label><Name>A</Name></Label></The_3D></QTM_Settings>",
                              "<QTM_Settings><Image><Camera><ID>1</ID></Camera></Image></QTM_Settings>",
                              "<QTM_Settings><General><Frequency>-3</Frequency></General></QTM_Settings>",
                              "<Settings/>", "not xml"}) {
    client->SendPacket(2, refused);
    const RawPacket reply = client->ReadNonData();
    EXPECT_EQ(reply.type, 0u) << refused;
    EXPECT_EQ(reply.text(), "Setting parameters failed") << refused;
  }
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(client->Command("GetParameters General 3D").text().c_str()), tinyxml2::XML_SUCCESS);
  EXPECT_EQ(doc.RootElement()->FirstChildElement("General")->FirstChildElement("Frequency")->IntText(), 50);
  std::vector<std::string> labels;
  for (auto* l = doc.RootElement()->FirstChildElement("The_3D")->FirstChildElement("Label"); l; l = l->NextSiblingElement("Label"))
    labels.emplace_back(l->FirstChildElement("Name")->GetText());
  EXPECT_EQ(labels, (std::vector<std::string>{"A", "B", "C"}));
  // The next capture samples the take at 50 Hz: half the frames, 20 ms apart, every other row.
  client->Send("StreamFrames AllFrames 3D");
  EXPECT_EQ(client->Command("Start").text(), "Starting measurement");
  std::vector<RawPacket> packets;
  ReadUntil(*client, [](const RawPacket& p) { return EventOf(p) == 4; }, &packets);
  std::int64_t k = 0;
  for (const RawPacket& p : packets) {
    if (p.type != 3) continue;
    EXPECT_EQ(U32(p.payload, 8), static_cast<std::uint32_t>(take.first_frame + k));
    EXPECT_EQ(static_cast<std::int64_t>(U32(p.payload, 0)), k * 20000);  // timestamp (low word)
    const std::string body = Components(p).at(0).second;
    EXPECT_EQ(Bits(F32(body, 8)), Bits(take.positions(2 * k, 0))) << k;
    ++k;
  }
  EXPECT_EQ(k, take.frame_count() / 2);
}

TEST(QtmEmulator, TakeControlChecksThePasswordOnlyWhenOneIsSet) {
  EmulatedTrackerOptions options = Options();
  options.password = "s3cret";
  EmulatedTracker guarded({AnalogTake()}, options);
  guarded.Start();
  auto client = Connect(guarded.port());
  EXPECT_EQ(client->Command("TakeControl").text(), "Wrong or missing password");
  EXPECT_EQ(client->Command("TakeControl guess").text(), "Wrong or missing password");
  EXPECT_EQ(client->Command("TakeControl s3cret").text(), "You are now master");
  auto other = Connect(guarded.port());
  EXPECT_NE(other->Command("TakeControl s3cret").text().find("is already master"), std::string::npos);

  EmulatedTracker open({AnalogTake()}, Options());
  open.Start();
  auto anyone = Connect(open.port());
  EXPECT_EQ(anyone->Command("TakeControl whatever").text(), "You are now master");
  EXPECT_EQ(anyone->Command("ReleaseControl").text(), "You are now a regular client");
  EXPECT_EQ(anyone->Command("ReleaseControl").text(), "You are already a regular client");
}

TEST(QtmEmulator, EventOrderRtFromFileNewCloseAndShutdown) {
  core::Take take = AnalogTake(500);  // 5 s: long enough that Stop and Close come while it runs
  take.metadata["timecode"] = "10:00:00:00";
  take.metadata["timecode_fps"] = "25";
  EmulatedTracker tracker({take}, Options());
  tracker.Start();
  auto client = Connect(tracker.port());
  EXPECT_EQ(client->Command("TakeControl").text(), "You are now master");
  EXPECT_EQ(client->Command("New").text(), "Creating new connection");
  EXPECT_EQ(EventOf(client->Read()), 1);  // Connected
  EXPECT_EQ(client->Command("Start rtfromfile").text(), "Starting RT from file");
  EXPECT_EQ(EventOf(client->Read()), 8);  // RTfromFileStarted
  EXPECT_EQ(EventOf(client->Command("GetState")), 8);
  EXPECT_EQ(client->Command("Stop").text(), "Stopping measurement");
  EXPECT_EQ(EventOf(client->Read()), 9);  // RTfromFileStopped
  EXPECT_EQ(EventOf(client->Command("GetState")), 9);
  // Close during a capture: CaptureStopped first, then ConnectionClosed.
  EXPECT_EQ(client->Command("Start").text(), "Starting measurement");
  EXPECT_EQ(EventOf(client->Read()), 3);
  EXPECT_EQ(client->Command("Close").text(), "Closing connection");
  std::vector<std::uint8_t> events;
  ReadUntil(*client, [&](const RawPacket& p) {
    if (p.type == 6) events.push_back(EventOf(p));
    return EventOf(p) == 2;
  }, nullptr);
  EXPECT_EQ(events, (std::vector<std::uint8_t>{4, 2}));
  EXPECT_EQ(EventOf(client->Command("GetState")), 2);
  // The parameters say what the stream does: SMPTE timecode at the take's 25 fps.
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(client->Command("GetParameters General").text().c_str()), tinyxml2::XML_SUCCESS);
  const auto* stamp = doc.RootElement()->FirstChildElement("General")->FirstChildElement("External_Timestamp");
  ASSERT_NE(stamp, nullptr);
  EXPECT_STREQ(stamp->FirstChildElement("Enabled")->GetText(), "True");
  EXPECT_STREQ(stamp->FirstChildElement("Type")->GetText(), "SMPTE");
  EXPECT_EQ(stamp->FirstChildElement("Frequency")->IntText(), 25);
  // Shutdown: QTMShuttingDown is the last packet before the connection closes.
  tracker.Stop();
  RawPacket last;
  for (RawPacket p = client->Read(); p.type != 99; p = client->Read()) last = p;
  EXPECT_EQ(EventOf(last), 12);
}

// A discovery client that only broadcasts (as the SDKs do) finds a tracker bound to loopback.
std::optional<std::string> BroadcastDiscover(const char* broadcast, std::uint16_t port, std::string* skip) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_BROADCAST, &one, sizeof(one));
  sockaddr_in local{};
  local.sin_family = AF_INET;
  ::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof(local));
  socklen_t len = sizeof(local);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &len);
  std::string request(10, '\0');
  request[0] = 10;
  request[4] = 7;
  request[8] = static_cast<char>(ntohs(local.sin_port) >> 8);  // reply port, big-endian
  request[9] = static_cast<char>(ntohs(local.sin_port) & 0xff);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port);
  ::inet_pton(AF_INET, broadcast, &to.sin_addr);
  if (::sendto(fd, request.data(), request.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)) < 0) {
    *skip = std::string("sending to ") + broadcast + " failed: " + std::strerror(errno) +
            " (this machine has no broadcast-capable interface)";
    ::close(fd);
    return std::nullopt;
  }
  std::optional<std::string> reply;
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, 5000) > 0) {
    char buffer[512];
    sockaddr_in from{};
    socklen_t from_len = sizeof(from);
    const ssize_t n = ::recvfrom(fd, buffer, sizeof(buffer), 0, reinterpret_cast<sockaddr*>(&from), &from_len);
    // The reply comes from where the tracker listens (127.0.0.1), which is where clients connect.
    EXPECT_EQ(ntohl(from.sin_addr.s_addr), INADDR_LOOPBACK) << broadcast;
    if (n > 10) reply = std::string(buffer + 8, static_cast<std::size_t>(n) - 8);
  }
  ::close(fd);
  return reply;
}

TEST(QtmEmulator, BroadcastOnlyDiscoveryFindsALoopbackTracker) {
  EmulatedTrackerOptions options = Options();
  options.discovery = true;
  options.discovery_port = 0;
  EmulatedTracker tracker({AnalogTake()}, options);
  tracker.Start();
  std::string skip;
  // The loopback network's broadcast address reaches every local socket bound to any address.
  const auto reply = BroadcastDiscover("127.255.255.255", tracker.discovery_port(), &skip);
  ASSERT_TRUE(reply) << skip;
  EXPECT_EQ(std::string(reply->c_str()), "facecap, QTM 2.x (facecap emulator), 5 cameras");
  const std::size_t nul = reply->find('\0');
  ASSERT_EQ(reply->size(), nul + 3);
  EXPECT_EQ(static_cast<unsigned char>((*reply)[nul + 1]) << 8 | static_cast<unsigned char>((*reply)[nul + 2]),
            tracker.port() - 1);  // the base port, big-endian
  // The limited broadcast a client on a LAN sends, when this machine has an interface for it.
  const auto limited = BroadcastDiscover("255.255.255.255", tracker.discovery_port(), &skip);
  if (!skip.empty()) GTEST_SKIP() << skip;
  ASSERT_TRUE(limited) << "a 255.255.255.255 request was sent but not answered";
}

// The other half of discovery: a loopback tracker answers only this machine. A remote sender
// cannot be made here, so the rule is checked on addresses: 192.0.2.1 (TEST-NET-1, documentation
// only, never a host's own) is refused, loopback and the machine's own addresses are answered,
// and a wider bind answers everyone.
TEST(QtmEmulator, ALoopbackTrackerAnswersDiscoveryOnlyFromThisMachine) {
  auto address = [](const char* ip) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(40000);
    EXPECT_EQ(::inet_pton(AF_INET, ip, &a.sin_addr), 1) << ip;
    return a;
  };
  EXPECT_FALSE(DiscoveryAnswers("127.0.0.1", address("192.0.2.1")));
  EXPECT_FALSE(DiscoveryAnswers("127.0.0.1", address("8.8.8.8")));
  EXPECT_TRUE(DiscoveryAnswers("127.0.0.1", address("127.0.0.1")));
  EXPECT_TRUE(DiscoveryAnswers("127.0.0.1", address("127.3.4.5")));
  EXPECT_TRUE(DiscoveryAnswers("0.0.0.0", address("192.0.2.1")));
  // One of this machine's own non-loopback addresses, if it has one, counts as local.
  ifaddrs* interfaces = nullptr;
  ASSERT_EQ(::getifaddrs(&interfaces), 0);
  for (const ifaddrs* i = interfaces; i; i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    sockaddr_in own = *reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
    if ((ntohl(own.sin_addr.s_addr) >> 24) == 127) continue;
    EXPECT_TRUE(DiscoveryAnswers("127.0.0.1", own)) << i->ifa_name;
  }
  ::freeifaddrs(interfaces);
  EXPECT_THROW(DiscoveryAnswers("not-an-address", address("127.0.0.1")), OptionsError);
}

TEST(QtmEmulator, UnlabelledTakesServeTracksWithoutLabelsAndLabelledOnesNoUnidentified) {
  core::Take a = AnalogTake(10), b({"U1", "U2"}, 10, 100.0);
  a.metadata["labelling"] = b.metadata["labelling"] = "unlabelled";
  for (std::int64_t f = 0; f < 10; ++f) b.Position(f, 0) = Eigen::Vector3f(1, 2, 3);  // U2 never seen
  EmulatedTracker tracker({a, b}, Options());  // 3 and 2 tracks: allowed, they have no labels to share
  tracker.Start();
  auto client = Connect(tracker.port());
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(client->Command("GetParameters 3D").text().c_str()), tinyxml2::XML_SUCCESS);
  EXPECT_EQ(doc.RootElement()->FirstChildElement("The_3D")->FirstChildElement("Labels")->IntText(), 0);
  client->Send("StreamFrames AllFrames 3D 3DNoLabels");
  EXPECT_EQ(client->Command("TakeControl").text(), "You are now master");
  EXPECT_EQ(client->Command("Start").text(), "Starting measurement");
  RawPacket data = ReadUntil(*client, [](const RawPacket& p) { return p.type == 3; }, nullptr);
  auto components = Components(data);
  ASSERT_EQ(components.size(), 2u);
  EXPECT_EQ(U32(components[0].second, 0), 0u);  // 3D: no labels
  ASSERT_EQ(U32(components[1].second, 0), 3u);  // 3DNoLabels: every track, id = track number
  EXPECT_EQ(U32(components[1].second, 8 + 12), 1u);
  EXPECT_EQ(Bits(F32(components[1].second, 8)), Bits(a.positions(0, 0)));

  EmulatedTracker labelled({AnalogTake(10)}, Options());
  labelled.Start();
  auto second = Connect(labelled.port());
  second->Send("StreamFrames AllFrames 3D 3DNoLabels");
  EXPECT_EQ(second->Command("TakeControl").text(), "You are now master");
  EXPECT_EQ(second->Command("Start").text(), "Starting measurement");
  data = ReadUntil(*second, [](const RawPacket& p) { return p.type == 3; }, nullptr);
  components = Components(data);
  ASSERT_EQ(components.size(), 2u);
  EXPECT_EQ(U32(components[0].second, 0), 3u);  // 3D: every label
  EXPECT_EQ(U32(components[1].second, 0), 0u);  // a labelled take has no unidentified markers
}

TEST(QtmEmulator, TheSimulatorsUnlabelledSessionIsServed) {
  const test::TempDir dir;
  sim::SimulationOptions options;
  options.out_dir = dir.path() / "session";
  options.sentences = 2;
  options.seed = 3;
  options.unlabelled = true;  // markers_unlabelled.c3d beside each take
  options.emotions = {core::Emotion::kNeutral};
  sim::Simulate(options);
  const auto takes = EmulatedTracker::LoadSessionTakes(options.out_dir, true);
  ASSERT_EQ(takes.size(), 2u);
  EmulatedTracker tracker(takes, Options());  // track counts may differ between the takes
  EXPECT_TRUE(tracker.description().unlabelled);
  EXPECT_TRUE(tracker.description().marker_names.empty());
}

TEST(QtmEmulator, OldVersionsAreRefusedNamingTheServedOnes) {
  EmulatedTracker tracker({AnalogTake()}, Options());
  tracker.Start();
  RawClient client(tracker.port());
  client.Read();
  for (const char* old : {"Version 1.0", "Version 1.1", "Version 1.22"})
    EXPECT_EQ(client.Command(old).text(), "Version NOT supported (this emulator serves 1.23 to 1.28)") << old;
}

}  // namespace
}  // namespace facecap::acq::qtm

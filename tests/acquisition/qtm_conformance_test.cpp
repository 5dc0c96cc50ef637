// The emulated tracker against a minimal client written from FACTS.md §1 alone: raw POSIX
// sockets and hand-packed little-endian bytes, deliberately not reusing protocol.cpp, so a
// shared misunderstanding between our encoder and decoder cannot hide here.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tinyxml2.h>

#include "acquisition/qtm/tracker_server.h"
#include "core/io/c3d.h"
#include "tests/acquisition/qtm_raw_client.h"
#include "tests/test_support.h"

namespace facecap::acq::qtm {
namespace {

using namespace raw;


core::Take MakeTake() {
  core::Take take({"LEar", "REar", "Chin"}, 60, 100.0);
  take.first_frame = 1;
  auto rng = test::Rng(11);
  std::uniform_real_distribution<float> coord(-300, 300);
  for (std::int64_t f = 0; f < take.frame_count(); ++f)
    for (int m = 0; m < 3; ++m) {
      if (m == 2 && f % 10 == 3) continue;  // an occlusion every 10 frames
      take.Position(f, m) = Eigen::Vector3f(coord(rng), coord(rng), coord(rng));
      take.residuals(f, m) = 0.25f + 0.01f * static_cast<float>(m);
      take.flags(f, m) = core::kMeasured;
    }
  core::AnalogChannel sync;
  sync.name = "sync";
  sync.unit = "V";
  sync.rate_hz = 200.0;
  for (int s = 0; s < 120; ++s) sync.samples.push_back(static_cast<float>(s) * 0.5f);
  take.analog.push_back(sync);
  take.metadata["timecode"] = "10:00:01:00";
  return take;
}

class Conformance : public ::testing::Test {
 protected:
  void SetUp() override {
    take_ = MakeTake();
    EmulatedTrackerOptions options;
    options.port = 0;
    options.autostart = false;
    options.discovery = true;
    options.discovery_port = 0;
    tracker_ = std::make_unique<EmulatedTracker>(std::vector<core::Take>{take_}, options);
    tracker_->Start();
  }
  // Connected, greeted and negotiated.
  std::unique_ptr<RawClient> Connect() {
    auto client = std::make_unique<RawClient>(tracker_->port());
    EXPECT_TRUE(client->connected());
    EXPECT_EQ(client->Read().text(), "QTM RT Interface connected.");
    EXPECT_EQ(client->Command("Version 1.28").text(), "Version set to 1.28");
    return client;
  }
  core::Take take_;
  std::unique_ptr<EmulatedTracker> tracker_;
};

TEST_F(Conformance, GreetingBytesAndVersionNegotiation) {
  RawClient client(tracker_->port());
  ASSERT_TRUE(client.connected());
  std::string raw;
  client.Read(&raw);
  // size 36 = 8 + 27 + NUL, type 1 (Command)
  EXPECT_EQ(raw, std::string("\x24\0\0\0\x01\0\0\0", 8) + "QTM RT Interface connected." + std::string(1, '\0'));
  for (const char* unsupported : {"Version 1.29", "Version 2.0", "Version 1.22"}) {
    const RawPacket reply = client.Command(unsupported);
    EXPECT_EQ(reply.type, 0u) << unsupported;  // Error
    // QTM's refusal, then which versions the emulator serves.
    EXPECT_EQ(reply.text(), "Version NOT supported (this emulator serves 1.23 to 1.28)") << unsupported;
  }
  const RawPacket ok = client.Command("Version 1.23");
  EXPECT_EQ(ok.type, 1u);
  EXPECT_EQ(ok.text(), "Version set to 1.23");
  EXPECT_EQ(client.Command("Version 1.28").text(), "Version set to 1.28");
  EXPECT_EQ(client.Command("Version").text(), "Version is 1.28");
}

TEST_F(Conformance, SimpleCommands) {
  auto client = Connect();
  EXPECT_EQ(client->Command("ByteOrder").text(), "Byte order is little endian");
  const RawPacket version = client->Command("QTMVersion");
  EXPECT_EQ(version.type, 1u);
  EXPECT_FALSE(version.text().empty());
  std::string raw;
  client->Send("GetState");
  client->Read(&raw);
  EXPECT_EQ(raw, std::string("\x09\0\0\0\x06\0\0\0\x01", 9));  // Event packet, state Connected
  for (const char* bad : {"Banana", "StreamFrames Sometimes 3D", "StreamFrames AllFrames Banana", "GetParameters Fish"}) {
    const RawPacket reply = client->Command(bad);
    EXPECT_EQ(reply.type, 0u) << bad;
    EXPECT_EQ(reply.text(), "Parse Error") << bad;
  }
  EXPECT_EQ(client->Command("gEtStAtE").type, 6u);  // commands are case-insensitive
  EXPECT_EQ(client->Command("SetQTMEvent marker1").text(), "Event set");
  EXPECT_EQ(client->Command("Trig").text(), "Trig ok");
  EXPECT_EQ(client->Read().type, 6u);  // the Trigger event
  EXPECT_EQ(client->Command("Start").text(), "You must be master to issue this command");
  client->Send("GetCurrentFrame 3D");
  const RawPacket none = client->Read();
  EXPECT_EQ(none.type, 4u);  // NoMoreData before any capture
  EXPECT_EQ(none.size, 8u);
}

TEST_F(Conformance, ParametersXml) {
  auto client = Connect();
  const RawPacket reply = client->Command("GetParameters 3D");
  ASSERT_EQ(reply.type, 2u);
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(reply.text().c_str()), tinyxml2::XML_SUCCESS);
  EXPECT_STREQ(doc.RootElement()->Name(), "QTM_Parameters_Ver_1.28");
  const auto* the_3d = doc.RootElement()->FirstChildElement("The_3D");
  ASSERT_NE(the_3d, nullptr);
  EXPECT_STREQ(the_3d->FirstChildElement("AxisUpwards")->GetText(), "+Z");
  ASSERT_NE(the_3d->FirstChildElement("CalibrationTime"), nullptr);
  EXPECT_EQ(the_3d->FirstChildElement("Labels")->IntText(), 3);
  std::vector<std::string> names;
  for (auto* label = the_3d->FirstChildElement("Label"); label; label = label->NextSiblingElement("Label")) {
    names.emplace_back(label->FirstChildElement("Name")->GetText());
    EXPECT_GE(label->FirstChildElement("RGBColor")->IntText(-1), 0);
  }
  EXPECT_EQ(names, take_.marker_names);

  const RawPacket all = client->Command("GetParameters All");
  doc.Parse(all.text().c_str());
  const auto* general = doc.RootElement()->FirstChildElement("General");
  ASSERT_NE(general, nullptr);
  EXPECT_EQ(general->FirstChildElement("Frequency")->IntText(), 100);
  EXPECT_NE(general->FirstChildElement("External_Time_Base")->FirstChildElement("Signal_Source"), nullptr);
  const auto* device = doc.RootElement()->FirstChildElement("Analog")->FirstChildElement("Device");
  ASSERT_NE(device, nullptr);
  EXPECT_EQ(device->FirstChildElement("Frequency")->IntText(), 200);
  EXPECT_STREQ(device->FirstChildElement("Channel")->FirstChildElement("Label")->GetText(), "sync");
}

TEST_F(Conformance, CaptureStreamsTheTakeBitExactly) {
  auto client = Connect();
  EXPECT_EQ(client->Command("TakeControl").text(), "You are now master");
  EXPECT_EQ(client->Command("New").text(), "Creating new connection");
  EXPECT_EQ(client->Read().payload, std::string(1, '\x01'));  // the Connected event New sends
  client->Send("StreamFrames AllFrames 3DRes");
  const RawPacket start = client->Command("Start");
  EXPECT_EQ(start.type, 1u);
  EXPECT_EQ(start.text(), "Starting measurement");
  std::string raw;
  client->Read(&raw);
  EXPECT_EQ(raw, std::string("\x09\0\0\0\x06\0\0\0\x03", 9));  // CaptureStarted
  const std::uint32_t markers = 3;
  for (std::int64_t row = 0; row < take_.frame_count(); ++row) {
    const RawPacket p = client->Read(&raw);
    ASSERT_EQ(p.type, 3u) << row;
    ASSERT_EQ(p.size, 8u + 16 + 8 + 8 + 16 * markers);
    const std::int64_t ts = static_cast<std::int64_t>(U32(raw, 8)) | static_cast<std::int64_t>(U32(raw, 12)) << 32;
    EXPECT_EQ(ts, row * 10000);                   // µs at 100 Hz
    EXPECT_EQ(U32(raw, 16), 1u + static_cast<std::uint32_t>(row));  // frame number
    EXPECT_EQ(U32(raw, 20), 1u);                  // one component
    EXPECT_EQ(U32(raw, 24), 8u + 8 + 16 * markers);
    EXPECT_EQ(U32(raw, 28), 9u);                  // 3DRes
    EXPECT_EQ(U32(raw, 32), markers);
    for (std::uint32_t m = 0; m < markers; ++m) {
      const std::size_t at = 40 + 16 * m;
      for (int k = 0; k < 3; ++k)
        EXPECT_EQ(Bits(F32(raw, at + 4 * k)), Bits(take_.positions(row, 3 * m + k))) << row << " " << m;
      EXPECT_EQ(F32(raw, at + 12), take_.residuals(row, m));
    }
  }
  client->Read(&raw);
  EXPECT_EQ(raw, std::string("\x09\0\0\0\x06\0\0\0\x04", 9));  // CaptureStopped
  client->Send("GetState");
  EXPECT_EQ(client->Read().payload, std::string(1, '\x04'));
}

TEST_F(Conformance, StopEndsTheCaptureAndComponentsAnalogTimecode) {
  auto client = Connect();
  EXPECT_EQ(client->Command("TakeControl").text(), "You are now master");
  client->Send("StreamFrames FrequencyDivisor:2 Analog Timecode 6D");
  EXPECT_EQ(client->Command("Start").text(), "Starting measurement");
  EXPECT_EQ(client->Read().payload, std::string(1, '\x03'));
  std::string raw;
  std::vector<std::uint32_t> frames;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(client->Read(&raw).type, 3u);
    const std::uint32_t row = U32(raw, 16) - 1;
    frames.push_back(row);
    ASSERT_EQ(U32(raw, 20), 2u);  // Analog + Timecode; 6D is accepted and left out
    EXPECT_EQ(U32(raw, 28), 3u);
    EXPECT_EQ(U32(raw, 32), 1u);  // one device
    EXPECT_EQ(U32(raw, 36), 1u);  // id 1
    EXPECT_EQ(U32(raw, 40), 1u);  // channels
    EXPECT_EQ(U32(raw, 44), 2u);  // 200 Hz / 100 Hz samples
    EXPECT_EQ(U32(raw, 48), 2 * row);
    EXPECT_EQ(F32(raw, 52), take_.analog[0].samples[2 * row]);
    EXPECT_EQ(F32(raw, 56), take_.analog[0].samples[2 * row + 1]);
    EXPECT_EQ(U32(raw, 64), 17u);  // Timecode
    EXPECT_EQ(U32(raw, 68), 1u);
    EXPECT_EQ(U32(raw, 72), 0u);   // SMPTE
    const std::uint32_t lo = U32(raw, 80);
    EXPECT_EQ(lo & 0x1f, 10u);                                   // hours
    EXPECT_EQ(lo >> 11 & 0x3f, 1u + row * 30 / 100 / 30);        // seconds
    EXPECT_EQ(lo >> 17 & 0x1f, (row * 30 / 100) % 30);           // frame at 30 fps
  }
  for (std::size_t i = 1; i < frames.size(); ++i) EXPECT_EQ(frames[i] - frames[i - 1], 2u);
  const RawPacket stop = client->Command("Stop");
  EXPECT_EQ(stop.text(), "Stopping measurement");
  EXPECT_EQ(client->ReadNonData().payload, std::string(1, '\x04'));  // CaptureStopped
  EXPECT_FALSE(tracker_->capturing());
  client->Send("StreamFrames Stop");
  client->Send("GetCurrentFrame 3D");
  const RawPacket current = client->Read(&raw);
  ASSERT_EQ(current.type, 3u);
  EXPECT_EQ(U32(raw, 28), 1u);  // 3D
}

TEST_F(Conformance, GetCaptureC3d) {
  auto client = Connect();
  EXPECT_EQ(client->Command("GetCaptureC3D").text(), "Sending capture");
  const RawPacket file = client->Read();
  ASSERT_EQ(file.type, 5u);
  const core::Take back = io::ParseC3d(
      std::span(reinterpret_cast<const std::uint8_t*>(file.payload.data()), file.payload.size()), "capture.c3d");
  EXPECT_EQ(back.frame_count(), take_.frame_count());
  EXPECT_EQ(back.marker_names, take_.marker_names);
}

TEST_F(Conformance, EleventhClientIsRefused) {
  std::vector<std::unique_ptr<RawClient>> clients;
  for (int i = 0; i < 10; ++i) clients.push_back(Connect());
  RawClient extra(tracker_->port());
  ASSERT_TRUE(extra.connected());
  const RawPacket refused = extra.Read();
  EXPECT_EQ(refused.type, 0u);
  EXPECT_EQ(refused.text(), "Connection refused. Max number of clients reached.");  // QTM's words
  EXPECT_EQ(extra.ReadBytes(1), "");  // and closed
  clients.pop_back();                 // one leaves → a new one gets in
  for (int i = 0; i < 50 && tracker_->client_count() > 9; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  auto again = Connect();
  EXPECT_EQ(tracker_->client_count(), 10);
}

TEST_F(Conformance, DiscoveryReply) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in me{};
  me.sin_family = AF_INET;
  me.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&me), sizeof(me)), 0);
  socklen_t len = sizeof(me);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&me), &len);
  const std::uint16_t reply_port = ntohs(me.sin_port);
  // u32 size 10, u32 type 7, u16 reply port big-endian
  const char request[10] = {10, 0, 0, 0, 7, 0, 0, 0, static_cast<char>(reply_port >> 8), static_cast<char>(reply_port & 0xff)};
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(tracker_->discovery_port());
  ASSERT_EQ(::sendto(fd, request, sizeof(request), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)), 10);
  pollfd p{fd, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 2000), 1);
  char buffer[512];
  const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
  ::close(fd);
  const std::string reply(buffer, static_cast<std::size_t>(n));
  const std::string info = "facecap, QTM 2.x (facecap emulator), 5 cameras";
  ASSERT_EQ(reply.size(), 8 + info.size() + 1 + 2);
  EXPECT_EQ(U32(reply, 0), reply.size());
  EXPECT_EQ(U32(reply, 4), 1u);
  EXPECT_EQ(std::string(reply.c_str() + 8), info);
  const std::uint16_t base = static_cast<std::uint16_t>(static_cast<unsigned char>(reply[reply.size() - 2]) << 8 |
                                                        static_cast<unsigned char>(reply[reply.size() - 1]));
  EXPECT_EQ(base, tracker_->port() - 1);
}

}  // namespace
}  // namespace facecap::acq::qtm

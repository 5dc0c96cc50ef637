// QTM RT codec: exact byte layouts (fixtures written by hand from the protocol documentation),
// round trips of every component, and every malformed input → ProtocolError, never a crash.
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "acquisition/qtm/parameters_xml.h"
#include "acquisition/qtm/protocol.h"
#include "tests/test_support.h"

namespace facecap::acq::qtm {
namespace {

// "09 00 00 00 ..." → bytes; spaces and newlines ignored.
std::string Hex(std::string_view hex) {
  std::string out;
  int nibble = -1;
  for (const char c : hex) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    const int v = std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : std::tolower(c) - 'a' + 10;
    if (nibble < 0) {
      nibble = v;
    } else {
      out.push_back(static_cast<char>(nibble << 4 | v));
      nibble = -1;
    }
  }
  return out;
}

Frame Decode(const std::string& packet) {
  PacketReader reader;
  reader.Feed(packet.data(), packet.size());
  const auto p = reader.Next();
  EXPECT_TRUE(p.has_value());
  EXPECT_EQ(p->type, PacketType::kData);
  return DecodeDataPacket(*p);
}

std::uint32_t Bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

TEST(QtmProtocol, EventAndCommandFixtures) {
  EXPECT_EQ(EncodeEvent(EventId::kCaptureStarted), Hex("09000000 06000000 03"));
  EXPECT_EQ(EncodeEvent(EventId::kCaptureStopped), Hex("09000000 06000000 04"));
  // 8 + "Version 1.28" (12) + NUL = 21 = 0x15
  EXPECT_EQ(EncodeCommand("Version 1.28"), Hex("15000000 01000000") + std::string("Version 1.28") + '\0');
  EXPECT_EQ(EncodeError("Parse Error").substr(0, 8), Hex("14000000 00000000"));
  EXPECT_EQ(EncodePacket(PacketType::kNoMoreData, {}), Hex("08000000 04000000"));
  Packet event;
  event.type = PacketType::kEvent;
  event.payload = std::string(1, '\x0d');
  EXPECT_EQ(DecodeEvent(event), 13);
  event.payload = "ab";
  EXPECT_THROW(DecodeEvent(event), ProtocolError);
}

// A captured 3DRes data packet: timestamp 1 s, frame 7, two markers (the second missing).
const char* k3dResFixture =
    "48000000 03000000"          // size 72, Data
    "40420f0000000000"           // timestamp_us 1000000
    "07000000 01000000"          // frame 7, 1 component
    "30000000 09000000"          // component size 48, type 9 (3DRes)
    "02000000 0000 0000"         // 2 markers, drop rate 0, out-of-sync 0
    "0000803f 00000040 00004040 0000003f"   // (1, 2, 3) residual 0.5
    "0000c07f 0000c07f 0000c07f 000080bf";  // NaN ×3, residual −1

TEST(QtmProtocol, ThreeDResFixtureBytesAndValues) {
  Frame frame;
  frame.timestamp_us = 1000000;
  frame.frame_number = 7;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  frame.positions = {1, 2, 3, nan, nan, nan};
  frame.residuals = {0.5f, -1.0f};
  const ComponentType components[] = {ComponentType::k3dRes};
  EXPECT_EQ(EncodeDataPacket(frame, components), Hex(k3dResFixture));

  const Frame back = Decode(Hex(k3dResFixture));
  EXPECT_EQ(back.frame_number, 7u);
  EXPECT_EQ(back.timestamp_us, 1000000);
  ASSERT_EQ(back.positions.size(), 6u);
  EXPECT_EQ(back.positions[0], 1.0f);
  EXPECT_EQ(back.positions[2], 3.0f);
  EXPECT_TRUE(std::isnan(back.positions[3]));
  EXPECT_EQ(back.residuals, (std::vector<float>{0.5f, -1.0f}));
}

// Analog (1 device, 2 channels × 2 samples, first sample 10) then Timecode 10:20:30:15.
TEST(QtmProtocol, AnalogAndTimecodeFixture) {
  const std::uint32_t lo = 10 | 20 << 5 | 30 << 11 | 15 << 17;
  char lo_hex[16];
  std::snprintf(lo_hex, sizeof(lo_hex), "%02x%02x%02x%02x", lo & 0xff, lo >> 8 & 0xff, lo >> 16 & 0xff, lo >> 24);
  const std::string fixture = Hex(std::string("5c000000 03000000"
                                              "0000000000000000 01000000 02000000"
                                              "2c000000 03000000 01000000"  // analog: 44 bytes, 1 device
                                              "01000000 02000000 02000000 0a000000"
                                              "0000803f 00000040 00004040 00008040"  // ch0: 1 2, ch1: 3 4
                                              "18000000 11000000 01000000"           // timecode: 24 bytes, 1
                                              "00000000 00000000") +
                                  lo_hex);
  Frame frame;
  frame.frame_number = 1;
  frame.analog.push_back({1, 10, 2, 2, {1, 2, 3, 4}});
  frame.timecodes.push_back(Timecode::Smpte(10, 20, 30, 15));
  const ComponentType components[] = {ComponentType::kAnalog, ComponentType::kTimecode};
  EXPECT_EQ(EncodeDataPacket(frame, components), fixture);
  const Frame back = Decode(fixture);
  ASSERT_EQ(back.analog.size(), 1u);
  EXPECT_EQ(back.analog[0].first_sample, 10u);
  EXPECT_EQ(back.analog[0].samples, (std::vector<float>{1, 2, 3, 4}));
  ASSERT_EQ(back.timecodes.size(), 1u);
  EXPECT_EQ(back.timecodes[0].hours(), 10);
  EXPECT_EQ(back.timecodes[0].minutes(), 20);
  EXPECT_EQ(back.timecodes[0].seconds(), 30);
  EXPECT_EQ(back.timecodes[0].frame(), 15);
}

Frame RandomFrame(std::mt19937_64& rng) {
  std::uniform_real_distribution<float> coord(-500, 500);
  Frame frame;
  frame.frame_number = static_cast<std::uint32_t>(rng());
  frame.timestamp_us = static_cast<std::int64_t>(rng() >> 8);
  for (int m = 0; m < 29; ++m) {
    const bool missing = rng() % 7 == 0;
    for (int k = 0; k < 3; ++k) frame.positions.push_back(missing ? std::nanf("") : coord(rng));
    frame.residuals.push_back(missing ? -1.0f : coord(rng) / 1000);
    if (!missing) frame.unlabelled.push_back({coord(rng), coord(rng), coord(rng), coord(rng) / 1000, static_cast<std::uint32_t>(m + 1)});
  }
  for (std::uint32_t d = 1; d <= 2; ++d) {
    AnalogBlock block{d, static_cast<std::uint32_t>(rng() % 1000), 3, 800, {}};
    for (int i = 0; i < 3 * 800; ++i) block.samples.push_back(coord(rng));
    frame.analog.push_back(block);
  }
  frame.timecodes.push_back(Timecode::Smpte(1, 2, 3, 4));
  frame.timecodes.push_back({Timecode::Kind::kCameraTime, 0x12345678, 0x9abcdef0});
  return frame;
}

void ExpectBitEqual(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(Bits(a[i]), Bits(b[i])) << i;
}

TEST(QtmProtocol, RoundTripEveryComponent) {
  auto rng = test::Rng(1);
  const Frame frame = RandomFrame(rng);
  for (const bool res : {false, true}) {
    const ComponentType labelled[] = {res ? ComponentType::k3dRes : ComponentType::k3d, ComponentType::kAnalog,
                                      ComponentType::kTimecode};
    const Frame back = Decode(EncodeDataPacket(frame, labelled));
    EXPECT_EQ(back.frame_number, frame.frame_number);
    EXPECT_EQ(back.timestamp_us, frame.timestamp_us);
    ExpectBitEqual(back.positions, frame.positions);
    if (res) ExpectBitEqual(back.residuals, frame.residuals);
    else EXPECT_EQ(back.residuals, std::vector<float>(29, -1.0f));
    ASSERT_EQ(back.analog.size(), 2u);
    for (int d = 0; d < 2; ++d) {
      EXPECT_EQ(back.analog[d].device_id, frame.analog[d].device_id);
      EXPECT_EQ(back.analog[d].first_sample, frame.analog[d].first_sample);
      EXPECT_EQ(back.analog[d].channel_count, 3u);
      EXPECT_EQ(back.analog[d].samples_per_channel, 800u);
      ExpectBitEqual(back.analog[d].samples, frame.analog[d].samples);
    }
    ASSERT_EQ(back.timecodes.size(), 2u);
    EXPECT_EQ(back.timecodes[1].kind, Timecode::Kind::kCameraTime);
    EXPECT_EQ(back.timecodes[1].hi, 0x12345678u);
    EXPECT_EQ(back.timecodes[1].lo, 0x9abcdef0u);

    const ComponentType unlabelled[] = {res ? ComponentType::k3dNoLabelsRes : ComponentType::k3dNoLabels};
    const Frame u = Decode(EncodeDataPacket(frame, unlabelled));
    ASSERT_EQ(u.unlabelled.size(), frame.unlabelled.size());
    for (std::size_t i = 0; i < u.unlabelled.size(); ++i) {
      EXPECT_EQ(Bits(u.unlabelled[i].x), Bits(frame.unlabelled[i].x));
      EXPECT_EQ(Bits(u.unlabelled[i].z), Bits(frame.unlabelled[i].z));
      EXPECT_EQ(u.unlabelled[i].id, frame.unlabelled[i].id);
      EXPECT_EQ(u.unlabelled[i].residual, res ? frame.unlabelled[i].residual : -1.0f);
    }
  }
}

TEST(QtmProtocol, EmptyAnalogDevicesAndComponentsAreLeftOut) {
  Frame frame;
  frame.analog.push_back({1, 0, 2, 0, {}});       // 0 samples: never on the wire
  frame.analog.push_back({2, 5, 1, 2, {7, 8}});
  const ComponentType analog[] = {ComponentType::kAnalog, ComponentType::kTimecode, ComponentType::k6d};
  const Frame back = Decode(EncodeDataPacket(frame, analog));
  ASSERT_EQ(back.analog.size(), 1u);
  EXPECT_EQ(back.analog[0].device_id, 2u);
  frame.analog.pop_back();
  const std::string packet = EncodeDataPacket(frame, analog);
  EXPECT_EQ(packet.size(), 24u);  // header + timestamp/frame/count, no component at all
  EXPECT_EQ(packet.substr(20, 4), Hex("00000000"));
}

TEST(QtmProtocol, PacketReaderSplitsAStreamFedByteByByte) {
  const std::string stream = EncodeCommand("QTM RT Interface connected.") + EncodeEvent(EventId::kTrigger) +
                             EncodePacket(PacketType::kNoMoreData, {}) + Hex(k3dResFixture);
  PacketReader reader;
  std::vector<Packet> packets;
  for (const char c : stream) {
    reader.Feed(&c, 1);
    while (auto p = reader.Next()) packets.push_back(*p);
  }
  ASSERT_EQ(packets.size(), 4u);
  EXPECT_EQ(packets[0].Text(), "QTM RT Interface connected.");
  EXPECT_EQ(packets[1].type, PacketType::kEvent);
  EXPECT_EQ(packets[2].type, PacketType::kNoMoreData);
  EXPECT_EQ(packets[3].offset, stream.size() - 72);
  EXPECT_EQ(reader.stream_offset(), stream.size());
}

TEST(QtmProtocol, PacketReaderRejectsLyingSizesWithTheirOffset) {
  for (const char* bad : {"07000000 01000000", "00000000 01000000", "01000001 01000000", "10000000 09000000"}) {
    PacketReader reader;
    const std::string bytes = EncodeEvent(EventId::kConnected) + Hex(bad);
    reader.Feed(bytes.data(), bytes.size());
    ASSERT_TRUE(reader.Next().has_value());
    try {
      reader.Next();
      FAIL() << bad;
    } catch (const ProtocolError& e) {
      EXPECT_GE(e.offset(), 9u) << bad;
      EXPECT_NE(std::string(e.what()).find("byte"), std::string::npos);
    }
  }
}

TEST(QtmProtocol, MalformedDataPayloadsThrow) {
  const std::string good = Hex(k3dResFixture).substr(8);
  auto decode = [](const std::string& payload) {
    DecodeDataPayload(AsBytes(payload), 8);
  };
  EXPECT_NO_THROW(decode(good));
  // Every truncation of a valid packet is an error, never an out-of-bounds read.
  for (std::size_t n = 0; n < good.size(); ++n) EXPECT_THROW(decode(good.substr(0, n)), ProtocolError) << n;
  std::string lying = good;
  lying[16] = '\x31';  // component size 49 > what remains
  EXPECT_THROW(decode(lying), ProtocolError);
  lying = good;
  lying[16] = '\x04';  // component size 4 < its own header
  EXPECT_THROW(decode(lying), ProtocolError);
  lying = good;
  std::memcpy(lying.data() + 24, Hex("ffffff7f").data(), 4);  // 2^31 markers
  EXPECT_THROW(decode(lying), ProtocolError);
  lying = good;
  std::memcpy(lying.data() + 12, Hex("ffffffff").data(), 4);  // 2^32−1 components
  EXPECT_THROW(decode(lying), ProtocolError);
  // Analog: huge device count, huge channels × samples.
  const std::string analog_head = Hex("0000000000000000 01000000 01000000");
  EXPECT_THROW(decode(analog_head + Hex("14000000 03000000 ffffffff 00000000 00000000")), ProtocolError);
  EXPECT_THROW(decode(analog_head + Hex("1c000000 03000000 01000000 01000000 ffffffff ffffffff 00000000")), ProtocolError);
  EXPECT_THROW(decode(analog_head + Hex("0c000000 11000000 ffffff0f")), ProtocolError);  // timecodes
  // An unknown component is skipped by its size.
  const Frame f = DecodeDataPayload(AsBytes(analog_head + Hex("0c000000 63000000 01020304")), 0);
  EXPECT_TRUE(f.positions.empty());
}

TEST(QtmProtocol, RandomCorruptionNeverCrashes) {
  auto rng = test::Rng(2);
  const Frame frame = RandomFrame(rng);
  const ComponentType all[] = {ComponentType::k3dRes, ComponentType::k3dNoLabels, ComponentType::kAnalog,
                               ComponentType::kTimecode};
  const std::string packet = EncodeDataPacket(frame, all).substr(8);
  int errors = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string bad = packet;
    for (int k = 0; k < 1 + static_cast<int>(rng() % 4); ++k) bad[rng() % bad.size()] = static_cast<char>(rng());
    if (rng() % 3 == 0) bad.resize(rng() % bad.size());
    try {
      DecodeDataPayload(AsBytes(bad), 0);
    } catch (const ProtocolError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
}

TEST(QtmProtocol, ComponentList) {
  EXPECT_EQ(ParseComponentList("3DRes analog:1,2  Timecode"),
            (std::vector<ComponentType>{ComponentType::k3dRes, ComponentType::kAnalog, ComponentType::kTimecode}));
  EXPECT_EQ(ParseComponentList("3dnolabelsres 6D skeleton:global").size(), 3u);
  EXPECT_THROW(ParseComponentList("3DRes Banana"), ProtocolError);
  EXPECT_THROW(ParseComponentList("   "), ProtocolError);
  EXPECT_FALSE(IsSupported(ComponentType::k6d));
  EXPECT_STREQ(ToString(ComponentType::k3dNoLabelsRes), "3DNoLabelsRes");
}

TEST(QtmProtocol, DiscoveryLayouts) {
  EXPECT_EQ(EncodeDiscoverRequest(0x1234), Hex("0a000000 07000000 1234"));
  EXPECT_EQ(DecodeDiscoverRequest(AsBytes(Hex("0a000000 07000000 1234"))), 0x1234);
  EXPECT_THROW(DecodeDiscoverRequest(AsBytes(Hex("0a000000 07000000 12"))), ProtocolError);
  EXPECT_THROW(DecodeDiscoverRequest(AsBytes(Hex("0a000000 01000000 1234"))), ProtocolError);
  const std::string reply = EncodeDiscoverReply({"lab, QTM 2.x, 5 cameras", 22222});
  EXPECT_EQ(reply.size(), 8u + 23 + 1 + 2);
  EXPECT_EQ(reply.substr(0, 8), Hex("22000000 01000000"));
  EXPECT_EQ(reply.substr(reply.size() - 2), Hex("56ce"));  // 22222 big-endian
  const DiscoverReply back = DecodeDiscoverReply(AsBytes(reply));
  EXPECT_EQ(back.info, "lab, QTM 2.x, 5 cameras");
  EXPECT_EQ(back.base_port, 22222);
  EXPECT_THROW(DecodeDiscoverReply(AsBytes(reply.substr(0, 20))), ProtocolError);
}

TEST(QtmParametersXml, RoundTripAndRequiredNodes) {
  StreamDescription d;
  d.rate_hz = 60;
  d.marker_names = {"LEar", "REar", "8.1 <lip>"};
  d.analog = {{"sync", "V", 6000, 1}, {"mic", "V", 6000, 1}, {"force", "N", 1200, 2}};
  const std::string xml = MakeParametersXml(d, ParameterSections::Parse("All"));
  EXPECT_EQ(xml.rfind("<QTM_Parameters_Ver_1.28>", 0), 0u);
  for (const char* node : {"<Frequency>60</Frequency>", "<Capture_Time>", "<Start_On_External_Trigger>",
                           "<Start_On_Trigger_NO>", "<Start_On_Trigger_NC>", "<Start_On_Trigger_Software>",
                           "<External_Time_Base>", "<Non_Periodic_Timeout>", "<Processing_Actions>",
                           "<RealTime_Processing_Actions>", "<Reprocessing_Actions>", "<Camera>", "<Marker_FOV>",
                           "<AxisUpwards>+Z</AxisUpwards>", "<CalibrationTime>", "<Labels>3</Labels>", "<RGBColor>",
                           "<Device_ID>2</Device_ID>", "<Channels>2</Channels>"})
    EXPECT_NE(xml.find(node), std::string::npos) << node;
  const StreamDescription back = ParseParametersXml(xml);
  EXPECT_EQ(back.rate_hz, 60);
  EXPECT_EQ(back.marker_names, d.marker_names);
  ASSERT_EQ(back.analog.size(), 3u);
  EXPECT_EQ(back.analog[1].name, "mic");
  EXPECT_EQ(back.analog[2].unit, "N");
  EXPECT_EQ(back.analog[2].rate_hz, 1200);
  EXPECT_EQ(back.analog[2].device_id, 2u);
  const std::string only_3d = MakeParametersXml(d, ParameterSections::Parse("3D"), {.version_minor = 23});
  EXPECT_EQ(only_3d.find("<General>"), std::string::npos);
  EXPECT_EQ(only_3d.rfind("<QTM_Parameters_Ver_1.23>", 0), 0u);
  EXPECT_THROW(ParameterSections::Parse("3D Banana"), ProtocolError);
  EXPECT_NO_THROW(ParameterSections::Parse("6D Force Skeleton:global"));
}

TEST(QtmParametersXml, GarbageIsAProtocolError) {
  for (const char* bad : {"", "<", "not xml at all", "<Other><The_3D/></Other>",
                          "<QTM_Parameters_Ver_1.28><The_3D><Labels>5</Labels><Label><Name>a</Name></Label></The_3D></QTM_Parameters_Ver_1.28>",
                          "<QTM_Parameters_Ver_1.28><The_3D><Labels>999999999999</Labels></The_3D></QTM_Parameters_Ver_1.28>",
                          "<QTM_Parameters_Ver_1.28><The_3D><Labels>-3</Labels></The_3D></QTM_Parameters_Ver_1.28>",
                          "<QTM_Parameters_Ver_1.28><General><Frequency>abc</Frequency></General></QTM_Parameters_Ver_1.28>",
                          "<QTM_Parameters_Ver_1.28><Analog><Device><Device_ID>1</Device_ID><Channels>2</Channels>"
                          "<Frequency>100</Frequency><Channel><Label>x</Label></Channel></Device></Analog></QTM_Parameters_Ver_1.28>"}) {
    EXPECT_THROW(ParseParametersXml(bad), ProtocolError) << bad;
  }
}

// Channels × samples of 2^31 each: 2^62 values, whose 4-byte size wraps to 0 in 64 bits. The
// check must divide, not multiply: a clean ProtocolError (a FormatError), never length_error.
TEST(QtmProtocol, AnalogCountsWhoseProductOverflowsAreAFormatError) {
  const std::string analog_head = Hex("0000000000000000 01000000 01000000");
  for (const char* counts : {"00000080 00000080", "ffffffff ffffffff", "00000040 00000001", "01000000 00000040"}) {
    const std::string payload = analog_head + Hex("1c000000 03000000 01000000 07000000") + Hex(counts) + Hex("00000000");
    try {
      DecodeDataPayload(AsBytes(payload), 8);
      FAIL() << counts;
    } catch (const FormatError& e) {
      EXPECT_EQ(e.path(), "QTM RT stream") << counts;
      EXPECT_EQ(e.position().byte_offset, 8u + 16 + 8 + 20) << counts;  // after the device header
      EXPECT_NE(std::string(e.what()).find("analog samples"), std::string::npos) << e.what();
    }
  }
  // Streamed, as a client meets it: the same error through the packet reader.
  const std::string packet = Hex("34000000 03000000") + analog_head + Hex("1c000000 03000000 01000000 07000000") +
                             Hex("00000080 00000080 00000000");
  PacketReader reader;
  reader.Feed(packet.data(), packet.size());
  const auto p = reader.Next();
  ASSERT_TRUE(p.has_value());
  EXPECT_THROW(DecodeDataPacket(*p), ProtocolError);
  // A frame that claims more samples than a packet can hold is refused by the encoder too.
  Frame frame;
  frame.analog.push_back({1, 0, 0x80000000u, 0x80000000u, {1.0f}});
  const ComponentType analog[] = {ComponentType::kAnalog};
  EXPECT_THROW(EncodeDataPacket(frame, analog), ProtocolError);
}

std::string General(const std::string& frequency) {
  return "<QTM_Parameters_Ver_1.28><General><Frequency>" + frequency + "</Frequency></General></QTM_Parameters_Ver_1.28>";
}

std::string AnalogDevice(const std::string& id, int channels, const std::string& frequency) {
  std::string xml = "<Device><Device_ID>" + id + "</Device_ID><Channels>" + std::to_string(channels) +
                    "</Channels><Frequency>" + frequency + "</Frequency>";
  for (int c = 0; c < channels; ++c) xml += "<Channel><Label>c" + std::to_string(c) + "</Label></Channel>";
  return xml + "</Device>";
}

std::string WithAnalog(const std::string& devices, const std::string& frequency = "60") {
  return "<QTM_Parameters_Ver_1.28><General><Frequency>" + frequency + "</Frequency></General><Analog>" + devices +
         "</Analog></QTM_Parameters_Ver_1.28>";
}

std::string Labels(int count) {
  std::string xml = "<QTM_Parameters_Ver_1.28><General><Frequency>60</Frequency></General><The_3D><Labels>" +
                    std::to_string(count) + "</Labels>";
  for (int i = 0; i < count; ++i) xml += "<Label><Name>m" + std::to_string(i) + "</Name></Label>";
  return xml + "</The_3D></QTM_Parameters_Ver_1.28>";
}

void ExpectRefused(const std::string& xml, const std::string& names) {
  try {
    ParseParametersXml(xml);
    ADD_FAILURE() << "accepted: " << names;
  } catch (const ProtocolError& e) {
    EXPECT_NE(std::string(e.what()).find(names), std::string::npos) << e.what();
  }
}

// Parameters that would size a take by the tracker's word are refused at start, naming the
// element: frequencies that are not finite rates in range, too many labels or channels.
TEST(QtmParametersXml, UnrecordableParametersAreRefusedNamingTheElement) {
  EXPECT_EQ(ParseParametersXml(General("60")).rate_hz, 60.0);
  for (const char* bad : {"1e300", "inf", "nan", "0", "-60", "0.01", "1e6"}) ExpectRefused(General(bad), "General/Frequency");
  EXPECT_EQ(ParseParametersXml(WithAnalog(AnalogDevice("1", 2, "1200"))).analog.size(), 2u);
  for (const char* bad : {"1e12", "nan", "0", "-1", "2e6"})
    ExpectRefused(WithAnalog(AnalogDevice("1", 2, bad)), "Analog/Device 1/Frequency");
  // In range per channel, but 100000 samples per 1 Hz camera frame: more than C3D stores.
  ExpectRefused(WithAnalog(AnalogDevice("1", 1, "100000"), "1"), "samples per");
  ExpectRefused(WithAnalog(AnalogDevice("1", 1, "60") + AnalogDevice("1", 1, "60")), "appears twice");
  ExpectRefused(WithAnalog(AnalogDevice("4294967296", 1, "60")), "does not fit 32 bits");
  ExpectRefused(WithAnalog(AnalogDevice("1", 5000, "60")), "Analog/Device 1/Channels = 5000");
  ExpectRefused(WithAnalog(AnalogDevice("1", 3000, "60") + AnalogDevice("2", 3000, "60")), "Analog/Device 2/Channels");
  EXPECT_EQ(ParseParametersXml(Labels(65535)).marker_names.size(), 65535u);
  ExpectRefused(Labels(200000), "The_3D/Labels = 200000");
}

}  // namespace
}  // namespace facecap::acq::qtm

// USB adapter: the framing (round trips, arbitrary splits, CRC resync, bounded lengths), UsbSource
// over the simulated device with every injected fault, and the libusb listing in a container.
#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "acquisition/usb/libusb_transport.h"
#include "acquisition/usb/simulated_usb_device.h"
#include "acquisition/usb/usb_framing.h"
#include "acquisition/usb/usb_source.h"
#include "core/error.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

using namespace std::chrono_literals;
using usb::FrameParser;
using usb::FrameRecord;

bool SameBits(float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }

FrameRecord RandomFrame(std::mt19937_64& rng, std::uint32_t number, int markers, int channels, int per_channel) {
  std::uniform_real_distribution<float> value(-500.0f, 500.0f);
  FrameRecord frame;
  frame.frame_number = number;
  frame.timestamp_us = 1'000'000'000'000ull + number * 5000ull;
  frame.analog_first_sample = number * static_cast<std::uint32_t>(per_channel);
  frame.analog_channel_count = static_cast<std::uint16_t>(channels);
  frame.samples_per_channel = static_cast<std::uint16_t>(per_channel);
  for (int i = 0; i < 3 * markers; ++i) frame.positions.push_back(i % 7 == 3 ? std::nanf("") : value(rng));
  for (int i = 0; i < channels * per_channel; ++i) frame.analog.push_back(value(rng));
  return frame;
}

void ExpectSameFrame(const FrameRecord& a, const FrameRecord& b) {
  EXPECT_EQ(a.frame_number, b.frame_number);
  EXPECT_EQ(a.timestamp_us, b.timestamp_us);
  EXPECT_EQ(a.analog_first_sample, b.analog_first_sample);
  EXPECT_EQ(a.analog_channel_count, b.analog_channel_count);
  EXPECT_EQ(a.samples_per_channel, b.samples_per_channel);
  ASSERT_EQ(a.positions.size(), b.positions.size());
  for (std::size_t i = 0; i < a.positions.size(); ++i) ASSERT_TRUE(SameBits(a.positions[i], b.positions[i])) << i;
  ASSERT_EQ(a.analog.size(), b.analog.size());
  for (std::size_t i = 0; i < a.analog.size(); ++i) ASSERT_TRUE(SameBits(a.analog[i], b.analog[i])) << i;
}

// --- Framing ---------------------------------------------------------------------------------

TEST(UsbFraming, CrcMatchesTheCcittFalseCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(usb::Crc16CcittFalse({reinterpret_cast<const std::uint8_t*>(check.data()), check.size()}), 0x29B1);
}

TEST(UsbFraming, HeaderLayoutIsLittleEndian) {
  const std::vector<std::uint8_t> bytes = usb::EncodeCommand(usb::Command::kStartStreaming);
  ASSERT_EQ(bytes.size(), 9u);
  EXPECT_EQ(bytes[0], 0x57);
  EXPECT_EQ(bytes[1], 0xFA);
  EXPECT_EQ(bytes[2], 1);   // version
  EXPECT_EQ(bytes[3], 16);  // command
  EXPECT_EQ(bytes[4], 1);
  EXPECT_EQ(bytes[5], 0);
  EXPECT_EQ(bytes[6], 1);   // start streaming
  const std::uint16_t crc = usb::Crc16CcittFalse(std::span(bytes.data(), 7));
  EXPECT_EQ(bytes[7] | bytes[8] << 8, crc);
}

TEST(UsbFraming, EveryRecordTypeRoundTrips) {
  auto rng = test::Rng(1);
  usb::DescriptionRecord description{200.0f, 2000.0f, false, {"LipUpper", "Läpp nedre", "Jaw"}, {"Sync", "Mic"}};
  const FrameRecord frame = RandomFrame(rng, 42, 3, 2, 10);
  const usb::EventRecord event{123456, usb::EventKind::kCaptureStarted, "capture started"};

  FrameParser parser;
  for (const auto& bytes : {usb::EncodeDescription(description), usb::EncodeFrame(frame), usb::EncodeEvent(event),
                            usb::EncodeCommand(usb::Command::kSendDescription)})
    parser.Feed(bytes);
  auto record = parser.Next();
  ASSERT_TRUE(record && record->type == usb::RecordType::kDescription);
  EXPECT_EQ(usb::DecodeDescription(record->payload), description);
  record = parser.Next();
  ASSERT_TRUE(record && record->type == usb::RecordType::kFrame);
  const auto decoded = usb::DecodeFrame(record->payload);
  ASSERT_TRUE(decoded);
  ExpectSameFrame(*decoded, frame);
  record = parser.Next();
  ASSERT_TRUE(record && record->type == usb::RecordType::kEvent);
  const auto decoded_event = usb::DecodeEvent(record->payload);
  ASSERT_TRUE(decoded_event);
  EXPECT_EQ(decoded_event->timestamp_us, 123456u);
  EXPECT_EQ(decoded_event->kind, usb::EventKind::kCaptureStarted);
  EXPECT_EQ(decoded_event->text, "capture started");
  record = parser.Next();
  ASSERT_TRUE(record && record->type == usb::RecordType::kCommand);
  EXPECT_EQ(usb::DecodeCommand(record->payload), usb::Command::kSendDescription);
  EXPECT_FALSE(parser.Next());
  EXPECT_EQ(parser.stats().records, 4u);
  EXPECT_EQ(parser.stats().crc_errors + parser.stats().header_errors + parser.stats().skipped_bytes, 0u);
}

TEST(UsbFraming, ArbitrarySplitsGiveTheSameRecords) {
  auto rng = test::Rng(2);
  std::vector<FrameRecord> frames;
  std::vector<std::uint8_t> stream;
  for (std::uint32_t f = 0; f < 60; ++f) {
    frames.push_back(RandomFrame(rng, 100 + f, 1 + static_cast<int>(f % 40), static_cast<int>(f % 3), static_cast<int>(f % 5)));
    const auto bytes = usb::EncodeFrame(frames.back());
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  for (const std::size_t max_chunk : {std::size_t{1}, std::size_t{3}, std::size_t{64}, std::size_t{1000}}) {
    FrameParser parser;
    std::vector<FrameRecord> got;
    for (std::size_t at = 0; at < stream.size();) {
      const std::size_t n = std::min(stream.size() - at, std::uniform_int_distribution<std::size_t>(1, max_chunk)(rng));
      parser.Feed(std::span(stream.data() + at, n));
      at += n;
      while (auto record = parser.Next()) got.push_back(*usb::DecodeFrame(record->payload));
      ASSERT_LE(parser.buffered_bytes(), usb::kMaxRecordBytes + max_chunk);
    }
    ASSERT_EQ(got.size(), frames.size()) << "chunks up to " << max_chunk;
    for (std::size_t i = 0; i < got.size(); ++i) ExpectSameFrame(got[i], frames[i]);
    EXPECT_EQ(parser.stats().skipped_bytes, 0u);
  }
}

TEST(UsbFraming, ResyncsAfterCorruptionAndGarbage) {
  auto rng = test::Rng(3);
  std::vector<std::uint8_t> stream = {0x00, 0x57, 0x13, 0xFA};  // leading noise
  for (std::uint32_t f = 0; f < 10; ++f) {
    auto bytes = usb::EncodeFrame(RandomFrame(rng, f, 5, 0, 0));
    if (f == 3) bytes[20] ^= 0x01;  // CRC failure
    if (f == 6) {                   // a fake magic with an absurd length, then real junk
      const std::uint8_t junk[] = {0x57, 0xFA, 0x01, 0x02, 0xFF, 0xFF, 0x99};
      stream.insert(stream.end(), std::begin(junk), std::end(junk));
    }
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  FrameParser parser;
  std::vector<std::uint32_t> numbers;
  for (std::size_t at = 0; at < stream.size(); at += 7) {
    parser.Feed(std::span(stream.data() + at, std::min<std::size_t>(7, stream.size() - at)));
    while (auto record = parser.Next()) numbers.push_back(usb::DecodeFrame(record->payload)->frame_number);
  }
  EXPECT_EQ(numbers, (std::vector<std::uint32_t>{0, 1, 2, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(parser.stats().crc_errors, 1u);
  EXPECT_EQ(parser.stats().header_errors, 1u);
  EXPECT_GT(parser.stats().skipped_bytes, 0u);
}

TEST(UsbFraming, MalformedPayloadsAreRejectedWithAReason) {
  auto rng = test::Rng(4);
  const auto bytes = usb::EncodeFrame(RandomFrame(rng, 1, 4, 1, 2));
  std::vector<std::uint8_t> payload(bytes.begin() + 6, bytes.end() - 2);
  std::string error;
  payload.pop_back();
  EXPECT_FALSE(usb::DecodeFrame(payload, &error));
  EXPECT_NE(error.find("needs"), std::string::npos) << error;
  EXPECT_FALSE(usb::DecodeFrame(std::span(payload.data(), 10), &error));
  const std::vector<std::uint8_t> names_unterminated = {0, 0, 0x48, 0x43, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 'a', 0, 'b'};
  EXPECT_FALSE(usb::DecodeDescription(names_unterminated, &error));
  EXPECT_FALSE(usb::DecodeCommand(std::vector<std::uint8_t>{9}, &error));
  EXPECT_THROW(usb::EncodeFrame(RandomFrame(rng, 1, 1025, 0, 0)), Error);
}

// --- UsbSource over the simulated device ----------------------------------------------------

struct Rig {
  SimulatedUsbDevice* device = nullptr;  // owned by source
  std::unique_ptr<UsbSource> source;
};

Rig MakeRig(const core::Take& take, SimulatedUsbDeviceOptions device_options, UsbSourceOptions options = {}) {
  Rig rig;
  auto device = std::make_unique<SimulatedUsbDevice>(take, device_options);
  rig.device = device.get();
  rig.source = std::make_unique<UsbSource>(std::move(device), options);
  return rig;
}

// Frames until `count` arrived or `limit` passed (never hangs); `each` sees every frame.
template <typename Each>
std::vector<Frame> Collect(MarkerSource& source, std::size_t count, std::chrono::milliseconds limit, Each each) {
  std::vector<Frame> frames;
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (frames.size() < count && std::chrono::steady_clock::now() < deadline)
    if (auto frame = source.NextFrame(20ms)) {
      frames.push_back(std::move(*frame));
      each(frames.size());
    }
  return frames;
}
std::vector<Frame> Collect(MarkerSource& source, std::size_t count, std::chrono::milliseconds limit) {
  return Collect(source, count, limit, [](std::size_t) {});
}

// Every frame in `frames` matches row (frame_number − first_frame) of the take bit for bit.
void ExpectFramesMatchTake(const std::vector<Frame>& frames, const core::Take& take) {
  const int per_frame = take.analog.empty() ? 0 : static_cast<int>(take.analog[0].rate_hz / take.rate_hz);
  for (const Frame& frame : frames) {
    const std::int64_t row = frame.frame_number - take.first_frame;
    ASSERT_GE(row, 0);
    ASSERT_LT(row, take.frame_count());
    EXPECT_EQ(frame.timestamp_us, std::llround(static_cast<double>(row) * 1e6 / take.rate_hz));
    ASSERT_EQ(frame.positions.size(), static_cast<std::size_t>(3 * take.marker_count()));
    for (int i = 0; i < 3 * take.marker_count(); ++i) ASSERT_TRUE(SameBits(frame.positions[i], take.positions(row, i))) << row;
    ASSERT_EQ(frame.analog.size(), take.analog.empty() ? 0u : 1u);
    if (take.analog.empty()) continue;
    const AnalogBlock& block = frame.analog[0];
    ASSERT_EQ(block.channel_count, take.analog.size());
    ASSERT_EQ(block.samples_per_channel, static_cast<std::uint32_t>(per_frame));
    EXPECT_EQ(block.first_sample, row * per_frame);
    for (std::size_t c = 0; c < take.analog.size(); ++c)
      for (int s = 0; s < per_frame; ++s)
        ASSERT_TRUE(SameBits(block.samples[c * per_frame + s], take.analog[c].samples[row * per_frame + s]));
  }
}

TEST(UsbSource, DeliversEveryFrameWithExactValues) {
  const core::Take take = SimulatedUsbDevice::SyntheticTake(8, 150, 200.0, test::Seed(), 2, 4, 7);
  SimulatedUsbDeviceOptions device;
  device.speed = 0;
  device.seed = test::Seed();
  Rig rig = MakeRig(take, device);
  rig.source->Start();
  const std::vector<Frame> frames = Collect(*rig.source, 150, 10s);
  ASSERT_EQ(frames.size(), 150u);
  for (std::size_t i = 0; i < frames.size(); ++i) ASSERT_EQ(frames[i].frame_number, take.first_frame + static_cast<std::int64_t>(i));
  ExpectFramesMatchTake(frames, take);
  const StreamDescription description = rig.source->description();
  EXPECT_EQ(description.rate_hz, 200.0);
  EXPECT_EQ(description.marker_names, take.marker_names);
  ASSERT_EQ(description.analog.size(), 2u);
  EXPECT_EQ(description.analog[1].name, "Analog 2");
  EXPECT_EQ(description.analog[1].rate_hz, 800.0);
  const SourceStatus status = rig.source->status();
  EXPECT_EQ(status.state, SourceState::kStreaming);
  EXPECT_EQ(status.frames_received, 150u);
  EXPECT_EQ(status.frames_dropped, 0u);
  rig.source->Stop();
  EXPECT_EQ(rig.source->status().state, SourceState::kFinished);
}

TEST(UsbSource, ShortReadsSplitRecordsAnywhere) {
  const core::Take take = SimulatedUsbDevice::SyntheticTake(20, 200, 100.0, test::Seed() + 1, 1, 10);
  SimulatedUsbDeviceOptions device;
  device.speed = 0;
  device.seed = test::Seed();
  device.max_transfer_bytes = 61;  // smaller than any frame, odd to misalign everything
  device.short_read_probability = 0.6;
  Rig rig = MakeRig(take, device);
  rig.source->Start();
  const std::vector<Frame> frames = Collect(*rig.source, 200, 10s);
  ASSERT_EQ(frames.size(), 200u);
  ExpectFramesMatchTake(frames, take);
  EXPECT_EQ(rig.source->status().frames_dropped, 0u);
  EXPECT_EQ(rig.source->stats().crc_errors, 0u);
  EXPECT_GT(rig.source->stats().transfers, 200u * 4);
}

TEST(UsbSource, StallIsClearedAndStreamingContinues) {
  const core::Take take = SimulatedUsbDevice::SyntheticTake(5, 100, 200.0, test::Seed());
  SimulatedUsbDeviceOptions device;
  device.seed = test::Seed();
  Rig rig = MakeRig(take, device);
  rig.source->Start();
  const auto frames = Collect(*rig.source, 100, 5s, [&](std::size_t n) {
    if (n == 20 || n == 60) rig.device->InjectStall();
  });
  ASSERT_EQ(frames.size(), 100u);
  ExpectFramesMatchTake(frames, take);
  EXPECT_EQ(rig.source->stats().stalls_cleared, 2u);
  EXPECT_EQ(rig.source->status().frames_dropped, 0u);
}

TEST(UsbSource, UnplugDisconnectsThenReconnectsWithACountedGap) {
  const core::Take take = SimulatedUsbDevice::SyntheticTake(5, 300, 200.0, test::Seed());
  SimulatedUsbDeviceOptions device;
  device.seed = test::Seed();
  Rig rig = MakeRig(take, device);
  rig.source->Start();
  bool saw_disconnected = false, enumerate_empty = false;
  const auto frames = Collect(*rig.source, 300 - 25, 8s, [&](std::size_t n) {
    if (n != 40) return;
    rig.device->Unplug(200ms, 25);
    enumerate_empty = rig.device->Enumerate().empty();
    const auto deadline = std::chrono::steady_clock::now() + 1s;
    while (!saw_disconnected && std::chrono::steady_clock::now() < deadline) {
      saw_disconnected = rig.source->status().state == SourceState::kDisconnected;
      std::this_thread::sleep_for(2ms);
    }
  });
  EXPECT_TRUE(enumerate_empty);
  EXPECT_TRUE(saw_disconnected);
  ASSERT_EQ(frames.size(), 275u);
  ExpectFramesMatchTake(frames, take);
  // One gap, of exactly the 25 rows lost while unplugged, somewhere after the 40th frame.
  std::vector<std::size_t> gaps;
  for (std::size_t i = 1; i < frames.size(); ++i)
    if (frames[i].frame_number != frames[i - 1].frame_number + 1) gaps.push_back(i);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_GE(gaps[0], 40u);
  EXPECT_EQ(frames[gaps[0]].frame_number - frames[gaps[0] - 1].frame_number, 26u);
  const SourceStatus status = rig.source->status();
  EXPECT_EQ(status.frames_dropped, 25u);
  EXPECT_EQ(status.frames_received, 275u);
  EXPECT_EQ(status.state, SourceState::kStreaming);
  EXPECT_EQ(rig.source->stats().reconnects, 1u);
  EXPECT_EQ(rig.device->opens(), 2u);
  EXPECT_FALSE(rig.device->Enumerate().empty());
  const std::vector<SourceEvent> events = rig.source->TakeEvents();
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, SourceEvent::Kind::kConnectionLost);
  EXPECT_EQ(events[1].kind, SourceEvent::Kind::kReconnected);
  EXPECT_LE(events[0].received_ns, events[1].received_ns);
}

TEST(UsbSource, SilenceBecomesStalledThenStreamingAgain) {
  const core::Take take = SimulatedUsbDevice::SyntheticTake(5, 120, 200.0, test::Seed());
  SimulatedUsbDeviceOptions device;
  device.seed = test::Seed();
  UsbSourceOptions options;
  options.stall_after = 100ms;
  options.read_timeout = 20ms;
  Rig rig = MakeRig(take, device, options);
  rig.source->Start();
  bool saw_stalled = false;
  const auto frames = Collect(*rig.source, 120, 8s, [&](std::size_t n) {
    if (n != 30) return;
    rig.device->GoSilent(400ms);
    const auto deadline = std::chrono::steady_clock::now() + 2s;
    while (!saw_stalled && std::chrono::steady_clock::now() < deadline) {
      saw_stalled = rig.source->status().state == SourceState::kStalled;
      std::this_thread::sleep_for(5ms);
    }
  });
  EXPECT_TRUE(saw_stalled);
  ASSERT_EQ(frames.size(), 120u);
  ExpectFramesMatchTake(frames, take);
  EXPECT_EQ(rig.source->status().state, SourceState::kStreaming);
  EXPECT_EQ(rig.source->status().frames_dropped, 0u);
  EXPECT_GT(rig.source->stats().timeouts, 3u);
}

TEST(UsbSource, CorruptFramesAreDroppedAndCounted) {
  const core::Take take = SimulatedUsbDevice::SyntheticTake(6, 100, 200.0, test::Seed());
  SimulatedUsbDeviceOptions device;  // real time, so the device has not sent everything yet
  device.seed = test::Seed();
  device.short_read_probability = 0.3;
  Rig rig = MakeRig(take, device);
  rig.device->CorruptNextFrames(1);  // row 0: no previous number, so no gap to see
  rig.source->Start();
  auto frames = Collect(*rig.source, 10, 5s);
  rig.device->CorruptNextFrames(3);
  auto rest = Collect(*rig.source, 86, 3s);  // 100 rows − 10 − the 4 corrupted
  frames.insert(frames.end(), rest.begin(), rest.end());
  ASSERT_EQ(frames.size(), 96u);
  EXPECT_FALSE(rig.source->NextFrame(100ms));
  ExpectFramesMatchTake(frames, take);
  EXPECT_EQ(rig.device->frames_corrupted(), 4u);
  EXPECT_EQ(rig.source->stats().crc_errors, 4u);
  EXPECT_EQ(rig.source->status().frames_dropped, 3u);
}

TEST(UsbSource, AbsentDeviceKeepsConnectingAndStopsPromptly) {
  SimulatedUsbDeviceOptions device;
  device.product_id = 0x0001;
  Rig rig = MakeRig(SimulatedUsbDevice::SyntheticTake(2, 10, 100.0, 1), device);
  rig.source->Start();
  EXPECT_FALSE(rig.source->NextFrame(150ms));
  const SourceStatus status = rig.source->status();
  EXPECT_EQ(status.state, SourceState::kConnecting);
  EXPECT_NE(status.message.find("1209:face not found"), std::string::npos) << status.message;
  const auto before = std::chrono::steady_clock::now();
  rig.source->Stop();
  EXPECT_LT(std::chrono::steady_clock::now() - before, 500ms);
}

TEST(UsbSource, UrlAndOptions) {
  const UsbSourceOptions options = ParseUsbUrl("usb://1209:FACE");
  EXPECT_EQ(options.vendor_id, 0x1209);
  EXPECT_EQ(options.product_id, 0xFACE);
  EXPECT_EQ(ParseUsbUrl("usb://0x16c0:05dc").product_id, 0x05dc);
  for (const char* bad : {"usb://", "usb://1209", "usb://12345:1", "usb://zz:1", "qtm://1209:face", "usb://1209:"})
    EXPECT_THROW(ParseUsbUrl(bad), OptionsError) << bad;
  UsbSourceOptions bad;
  bad.reconnect_max = 1ms;
  bad.reconnect_initial = 5ms;
  try {
    bad.Check();
    FAIL();
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("reconnect_max"), std::string::npos);
  }
  SimulatedUsbDeviceOptions device;
  device.short_read_probability = 2;
  EXPECT_THROW(device.Check(), OptionsError);
}

// --- libusb ---------------------------------------------------------------------------------

TEST(LibusbTransport, ListingWorksWithoutUsbHardware) {
  std::string error;
  std::vector<UsbDeviceInfo> devices;
  EXPECT_NO_THROW(devices = ListUsbDevices(&error));
  if (devices.empty()) std::printf("no USB devices visible%s%s\n", error.empty() ? "" : ": ", error.c_str());
  for (const UsbDeviceInfo& info : devices) EXPECT_TRUE(info.vendor_id != 0 || info.product_id != 0 || info.bus != 0);
  const KnownUsbDevice* known = FindKnownUsbDevice(0x1209, 0xFACE);
  ASSERT_NE(known, nullptr);
  EXPECT_TRUE(known->facecap_framing);
  EXPECT_EQ(FindKnownUsbDevice(0x1209, 0x0000), nullptr);
}

TEST(LibusbTransport, OpeningAnAbsentDeviceFailsWithAReason) {
  LibusbTransport transport;
  EXPECT_FALSE(transport.Open(0x1209, 0xFACE));
  EXPECT_FALSE(transport.last_error().empty());
  std::uint8_t buffer[64];
  EXPECT_EQ(transport.BulkRead(buffer, 10ms).status, TransferResult::Status::kNoDevice);
  transport.Close();
}

}  // namespace
}  // namespace facecap::acq

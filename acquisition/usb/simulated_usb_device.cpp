#include "acquisition/usb/simulated_usb_device.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "acquisition/usb/usb_framing.h"
#include "core/error.h"
#include "core/options.h"

namespace facecap::acq {
namespace {

// How far the device runs ahead of a host that is not reading (its FIFO), before it waits.
constexpr std::size_t kDeviceFifoBytes = 64 * 1024;

std::int64_t FloorSamples(std::int64_t row, double analog_rate_hz, double rate_hz) {
  // The epsilon keeps integer ratios (1000 Hz analog at 100 Hz) from flooring 9.9999 to 9.
  return static_cast<std::int64_t>(std::floor(static_cast<double>(row) * analog_rate_hz / rate_hz + 1e-9));
}

}  // namespace

void SimulatedUsbDeviceOptions::Check() const {
  const char* owner = "SimulatedUsbDeviceOptions";
  CheckOption(speed >= 0.0 && std::isfinite(speed), owner, "speed", speed, "must be >= 0 (0 = as fast as read)");
  CheckOption(max_transfer_bytes >= 1, owner, "max_transfer_bytes", max_transfer_bytes, "must be >= 1");
  CheckOption(short_read_probability >= 0.0 && short_read_probability <= 1.0, owner, "short_read_probability",
              short_read_probability, "must be in [0, 1]");
  CheckOption(corrupt_probability >= 0.0 && corrupt_probability <= 1.0, owner, "corrupt_probability",
              corrupt_probability, "must be in [0, 1]");
}

SimulatedUsbDevice::SimulatedUsbDevice(core::Take take, SimulatedUsbDeviceOptions options)
    : take_(std::move(take)), options_(options), rng_(options.seed) {
  options_.Check();
  if (!(take_.rate_hz > 0.0)) throw Error("simulated USB device: the take has no frame rate");
  if (take_.frame_count() < 1) throw Error("simulated USB device: the take has no frames");
  if (static_cast<std::size_t>(take_.marker_count()) > usb::kMaxMarkers)
    throw Error("simulated USB device: " + std::to_string(take_.marker_count()) + " markers exceed the protocol's 1024");
  if (!take_.analog.empty()) {
    analog_rate_hz_ = take_.analog.front().rate_hz;
    for (const core::AnalogChannel& channel : take_.analog)
      if (channel.rate_hz != analog_rate_hz_)
        throw Error("simulated USB device: analog channels at different rates; the protocol has one analog rate");
    if (take_.analog.size() > usb::kMaxAnalogChannels) throw Error("simulated USB device: more than 256 analog channels");
    analog_per_frame_ = static_cast<int>(std::ceil(analog_rate_hz_ / take_.rate_hz - 1e-9));
  }
  const std::size_t largest = 24 + 12 * std::size_t(take_.marker_count()) + 4 * take_.analog.size() * std::size_t(analog_per_frame_);
  if (largest > usb::kMaxPayloadBytes)
    throw Error("simulated USB device: a frame of this take needs " + std::to_string(largest) +
                " payload bytes, more than the protocol's 16384");
}

core::Take SimulatedUsbDevice::SyntheticTake(int markers, std::int64_t frames, double rate_hz, std::uint64_t seed,
                                             int analog_channels, int analog_per_frame, int missing_every) {
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("M" + std::to_string(m + 1));
  core::Take take(names, frames, rate_hz);
  take.first_frame = 1;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> base(-100.0, 100.0), phase(0.0, 2 * std::numbers::pi), hz(0.2, 3.0);
  for (int m = 0; m < markers; ++m) {
    const double x0 = base(rng), y0 = base(rng), z0 = 1000.0 + base(rng), p = phase(rng), f = hz(rng);
    for (std::int64_t row = 0; row < frames; ++row) {
      if (missing_every > 0 && (row * markers + m) % missing_every == 0) continue;  // left missing
      const double w = 2 * std::numbers::pi * f * static_cast<double>(row) / rate_hz + p;
      take.Position(row, m) = Eigen::Vector3f(static_cast<float>(x0 + 5 * std::sin(w)), static_cast<float>(y0 + 3 * std::cos(w)),
                                              static_cast<float>(z0 + 2 * std::sin(2 * w)));
      take.residuals(row, m) = 0.25f;
      take.flags(row, m) = core::kMeasured;
    }
  }
  for (int c = 0; c < analog_channels; ++c) {
    core::AnalogChannel channel;
    channel.name = "Analog " + std::to_string(c + 1);
    channel.unit = "V";
    channel.rate_hz = rate_hz * analog_per_frame;
    const double p = phase(rng);
    for (std::int64_t s = 0; s < frames * analog_per_frame; ++s)
      channel.samples.push_back(static_cast<float>(std::sin(0.05 * static_cast<double>(s) + p)));
    take.analog.push_back(std::move(channel));
  }
  return take;
}

std::vector<std::uint8_t> SimulatedUsbDevice::EncodeRowLocked(std::int64_t index) {
  const std::int64_t frames = take_.frame_count();
  const std::int64_t row = index % frames, loop = index / frames;
  usb::FrameRecord record;
  record.frame_number = static_cast<std::uint32_t>(take_.first_frame + index);
  record.timestamp_us = static_cast<std::uint64_t>(std::llround(static_cast<double>(index) * 1e6 / take_.rate_hz));
  const auto positions = take_.positions.row(row);
  record.positions.assign(positions.data(), positions.data() + positions.size());
  if (!take_.analog.empty()) {
    const std::int64_t begin = FloorSamples(row, analog_rate_hz_, take_.rate_hz);
    const std::int64_t end = FloorSamples(row + 1, analog_rate_hz_, take_.rate_hz);
    const auto per_loop = static_cast<std::int64_t>(take_.analog.front().samples.size());
    const std::int64_t first = std::min(begin, per_loop), count = std::max<std::int64_t>(0, std::min(end, per_loop) - first);
    record.analog_first_sample = static_cast<std::uint32_t>(loop * per_loop + first);
    record.analog_channel_count = static_cast<std::uint16_t>(take_.analog.size());
    record.samples_per_channel = static_cast<std::uint16_t>(count);
    for (const core::AnalogChannel& channel : take_.analog) {
      const auto at = std::min<std::int64_t>(first, static_cast<std::int64_t>(channel.samples.size()));
      const auto n = std::min<std::int64_t>(count, static_cast<std::int64_t>(channel.samples.size()) - at);
      record.analog.insert(record.analog.end(), channel.samples.begin() + at, channel.samples.begin() + at + n);
      record.analog.resize(record.analog.size() + static_cast<std::size_t>(count - n), 0.0f);  // short channel
    }
  }
  std::vector<std::uint8_t> bytes = usb::EncodeFrame(record);
  std::bernoulli_distribution corrupt(options_.corrupt_probability);
  if (corrupt_next_ > 0 || corrupt(rng_)) {
    if (corrupt_next_ > 0) --corrupt_next_;
    // A payload byte, so the record is certain to fail its CRC rather than change length.
    std::uniform_int_distribution<std::size_t> at(usb::kHeaderBytes, bytes.size() - usb::kCrcBytes - 1);
    bytes[at(rng_)] ^= 0xA5;
    ++frames_corrupted_;
  }
  ++frames_sent_;
  return bytes;
}

void SimulatedUsbDevice::QueueDescriptionLocked() {
  usb::DescriptionRecord description;
  description.rate_hz = static_cast<float>(take_.rate_hz);
  description.analog_rate_hz = static_cast<float>(analog_rate_hz_);
  description.marker_names = take_.marker_names;
  for (const core::AnalogChannel& channel : take_.analog) description.analog_names.push_back(channel.name);
  QueueLocked(usb::EncodeDescription(description));
}

void SimulatedUsbDevice::QueueLocked(const std::vector<std::uint8_t>& bytes) {
  pending_.insert(pending_.end(), bytes.begin(), bytes.end());
  produced_bytes_ += bytes.size();
}

void SimulatedUsbDevice::FlushLocked() {
  if (!pending_frames_.empty()) next_index_ = pending_frames_.front().second;
  pending_frames_.clear();
  pending_.clear();
  delivered_bytes_ = produced_bytes_;
}

void SimulatedUsbDevice::UpdatePlugLocked(Clock::time_point now) {
  if (!plugged_ && now >= replug_at_) plugged_ = true;
}

SimulatedUsbDevice::Clock::time_point SimulatedUsbDevice::ProduceLocked(Clock::time_point now) {
  const auto never = now + std::chrono::hours(1);
  if (!streaming_) return never;
  if (silent_until_ != Clock::time_point{}) {
    if (now < silent_until_) return silent_until_;
    // Resume where it paused, paced from the end of the silence (nothing is lost).
    anchor_time_ = silent_until_;
    anchor_index_ = next_index_;
    silent_until_ = {};
  }
  const std::int64_t frames = take_.frame_count();
  auto due = [&](std::int64_t index) {
    const double seconds = static_cast<double>(index - anchor_index_) / (take_.rate_hz * options_.speed);
    return anchor_time_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  };
  while (options_.loop || next_index_ < frames) {
    if (options_.speed > 0.0 && due(next_index_) > now) return due(next_index_);
    const std::size_t fifo = options_.speed > 0.0 ? kDeviceFifoBytes : 2 * options_.max_transfer_bytes;
    if (pending_.size() >= fifo) return options_.speed > 0.0 ? now + std::chrono::milliseconds(1) : now;
    const std::int64_t index = next_index_++;
    QueueLocked(EncodeRowLocked(index));
    pending_frames_.emplace_back(produced_bytes_, index);
  }
  return never;  // finished: silence from here on
}

std::vector<UsbDeviceInfo> SimulatedUsbDevice::Enumerate() {
  std::lock_guard lock(mutex_);
  UpdatePlugLocked(Clock::now());
  if (!plugged_) return {};
  UsbDeviceInfo info;
  info.vendor_id = options_.vendor_id;
  info.product_id = options_.product_id;
  info.bus = 1;
  info.address = static_cast<std::uint8_t>(2 + opens_ % 100);  // a re-plug gets a new address
  info.manufacturer = "facecap";
  info.product = "simulated tracker";
  info.known_name = "simulated facecap device";
  return {info};
}

bool SimulatedUsbDevice::Open(std::uint16_t vendor_id, std::uint16_t product_id) {
  std::lock_guard lock(mutex_);
  const auto now = Clock::now();
  UpdatePlugLocked(now);
  if (!plugged_ || vendor_id != options_.vendor_id || product_id != options_.product_id) {
    char id[16];
    std::snprintf(id, sizeof id, "%04x:%04x", vendor_id, product_id);
    last_error_ = std::string("USB device ") + id + " not found";
    return false;
  }
  open_ = true;
  stalled_ = false;
  streaming_ = true;
  ++opens_;
  FlushLocked();
  QueueDescriptionLocked();
  anchor_time_ = now;
  anchor_index_ = next_index_;
  last_error_.clear();
  return true;
}

TransferResult SimulatedUsbDevice::BulkRead(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  const auto deadline = Clock::now() + std::max(timeout, std::chrono::milliseconds(1));
  while (true) {
    const auto now = Clock::now();
    UpdatePlugLocked(now);
    if (!open_) return {TransferResult::Status::kNoDevice, 0, "LIBUSB_ERROR_NO_DEVICE (simulated unplug)"};
    if (stalled_) return {TransferResult::Status::kStall, 0, "LIBUSB_ERROR_PIPE (simulated stall)"};
    const auto next_due = ProduceLocked(now);
    if (!pending_.empty()) break;
    if (now >= deadline) return {TransferResult::Status::kTimeout, 0, "LIBUSB_ERROR_TIMEOUT"};
    changed_.wait_until(lock, std::min(next_due, deadline));
  }
  std::size_t n = std::min({buffer.size(), pending_.size(), options_.max_transfer_bytes});
  std::bernoulli_distribution shorten(options_.short_read_probability);
  if (n > 1 && shorten(rng_)) n = std::uniform_int_distribution<std::size_t>(1, n - 1)(rng_);
  std::copy_n(pending_.begin(), n, buffer.begin());
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
  delivered_bytes_ += n;
  while (!pending_frames_.empty() && pending_frames_.front().first <= delivered_bytes_) pending_frames_.pop_front();
  return {TransferResult::Status::kOk, n, {}};
}

TransferResult SimulatedUsbDevice::Write(std::span<const std::uint8_t> bytes, std::chrono::milliseconds) {
  std::lock_guard lock(mutex_);
  if (!open_) return {TransferResult::Status::kNoDevice, 0, "LIBUSB_ERROR_NO_DEVICE (simulated unplug)"};
  usb::FrameParser parser;
  parser.Feed(bytes);
  while (auto record = parser.Next()) {
    if (record->type != usb::RecordType::kCommand) continue;
    const auto command = usb::DecodeCommand(record->payload);
    if (!command) continue;
    switch (*command) {
      case usb::Command::kStartStreaming:
        if (!streaming_) {
          anchor_time_ = Clock::now();
          anchor_index_ = next_index_;
        }
        streaming_ = true;
        break;
      case usb::Command::kStopStreaming: streaming_ = false; break;
      case usb::Command::kSendDescription: QueueDescriptionLocked(); break;
    }
  }
  changed_.notify_all();
  return {TransferResult::Status::kOk, bytes.size(), {}};
}

bool SimulatedUsbDevice::ClearHalt() {
  std::lock_guard lock(mutex_);
  if (!open_) return false;
  stalled_ = false;
  return true;
}

void SimulatedUsbDevice::Close() {
  std::lock_guard lock(mutex_);
  open_ = false;
  FlushLocked();
}

bool SimulatedUsbDevice::WaitForDevice(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  const auto deadline = Clock::now() + timeout;
  UpdatePlugLocked(Clock::now());
  if (!plugged_) changed_.wait_until(lock, std::min(deadline, replug_at_));
  UpdatePlugLocked(Clock::now());
  return plugged_;
}

std::string SimulatedUsbDevice::last_error() const {
  std::lock_guard lock(mutex_);
  return last_error_;
}

void SimulatedUsbDevice::InjectStall() {
  std::lock_guard lock(mutex_);
  stalled_ = true;
  changed_.notify_all();
}

void SimulatedUsbDevice::Unplug(std::chrono::milliseconds down_for, std::uint32_t frames_lost) {
  std::lock_guard lock(mutex_);
  plugged_ = open_ = stalled_ = false;
  replug_at_ = Clock::now() + down_for;
  FlushLocked();
  next_index_ += frames_lost;
  changed_.notify_all();
}

void SimulatedUsbDevice::GoSilent(std::chrono::milliseconds silent_for) {
  std::lock_guard lock(mutex_);
  silent_until_ = Clock::now() + silent_for;
  changed_.notify_all();
}

void SimulatedUsbDevice::CorruptNextFrames(int count) {
  std::lock_guard lock(mutex_);
  corrupt_next_ += count;
}

std::uint64_t SimulatedUsbDevice::frames_sent() const {
  std::lock_guard lock(mutex_);
  return frames_sent_;
}
std::uint64_t SimulatedUsbDevice::frames_corrupted() const {
  std::lock_guard lock(mutex_);
  return frames_corrupted_;
}
std::uint64_t SimulatedUsbDevice::opens() const {
  std::lock_guard lock(mutex_);
  return opens_;
}
bool SimulatedUsbDevice::finished() const {
  std::lock_guard lock(mutex_);
  return !options_.loop && next_index_ >= take_.frame_count();
}

}  // namespace facecap::acq

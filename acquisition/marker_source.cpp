#include "acquisition/marker_source.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include <fmt/format.h>

#include "acquisition/qtm/qtm_client.h"
#include "acquisition/replay/replay_source.h"
#include "acquisition/usb/libusb_transport.h"
#include "acquisition/usb/usb_source.h"
#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::acq {
namespace {

bool InRange(double value, double low, double high) { return std::isfinite(value) && value >= low && value <= high; }

[[noreturn]] void UnknownScheme(const std::string& url) {
  throw OptionsError("unknown source \"" + url +
                     "\": use qtm://HOST[:PORT] (Qualisys QTM RT or facecap tracker-sim), replay://FILE[?speed=X] "
                     "or usb://VID:PID");
}

}  // namespace

SourceChannel::SourceChannel(std::size_t capacity, WhenFull when_full)
    : capacity_(std::max<std::size_t>(capacity, 1)), when_full_(when_full) {}

bool SourceChannel::WaitForRoom(std::unique_lock<std::mutex>& lock) {
  if (when_full_ == WhenFull::kWait)
    space_ready_.wait(lock, [&] { return closed_ || queue_.size() < capacity_; });
  return !closed_;
}

void SourceChannel::QueueLocked(Frame frame) {
  if (queue_.size() >= capacity_) {  // kDropOldest: never block the producer on a slow consumer
    queue_.pop_front();
    ++queue_drops_;
    ++status_.frames_dropped;
  }
  queue_.push_back(std::move(frame));
}

void SourceChannel::PushEvent(SourceEvent::Kind kind, std::string text, std::int64_t received_ns) {
  std::lock_guard lock(mutex_);
  events_.push_back({kind, std::move(text), received_ns});
}

void SourceChannel::SetState(SourceState state, const std::string& message) {
  {
    std::lock_guard lock(mutex_);
    if (status_.state == state && status_.message == message) return;
    status_.state = state;
    status_.message = message;
    ++status_.status_sequence;
  }
  frame_ready_.notify_all();
}

bool SourceChannel::SleepUntil(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  wake_.wait_until(lock, deadline, [&] { return closed_; });
  return !closed_;
}

void SourceChannel::Close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  frame_ready_.notify_all();
  space_ready_.notify_all();
  wake_.notify_all();
}

void SourceChannel::Open() {
  std::lock_guard lock(mutex_);
  closed_ = false;
}

bool SourceChannel::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

std::optional<Frame> SourceChannel::NextFrame(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  frame_ready_.wait_for(lock, timeout, [&] {
    return !queue_.empty() || closed_ || status_.state == SourceState::kFinished;
  });
  if (queue_.empty()) return std::nullopt;
  Frame frame = std::move(queue_.front());
  queue_.pop_front();
  lock.unlock();
  space_ready_.notify_one();
  return frame;
}

std::vector<SourceEvent> SourceChannel::TakeEvents() {
  std::lock_guard lock(mutex_);
  return std::exchange(events_, {});
}

SourceStatus SourceChannel::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

SourceState SourceChannel::state() const {
  std::lock_guard lock(mutex_);
  return status_.state;
}

std::uint64_t SourceChannel::queue_drops() const {
  std::lock_guard lock(mutex_);
  return queue_drops_;
}

std::size_t SourceChannel::queued() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

const char* ToString(SourceState state) {
  switch (state) {
    case SourceState::kConnecting: return "connecting";
    case SourceState::kStreaming: return "streaming";
    case SourceState::kStalled: return "stalled";
    case SourceState::kDisconnected: return "disconnected";
    case SourceState::kFinished: return "finished";
  }
  return "?";
}

std::string DescriptionProblem(const StreamDescription& d) {
  if (!InRange(d.rate_hz, kMinStreamRateHz, kMaxStreamRateHz))
    return fmt::format("rate_hz = {:g} must be in [{:g}, {:g}] Hz (the tracker's frame rate)", d.rate_hz, kMinStreamRateHz,
                       kMaxStreamRateHz);
  if (d.marker_names.size() > kMaxStreamMarkers)
    return fmt::format("marker_names has {} labels; a take holds at most {} markers (the C3D limit)",
                       d.marker_names.size(), kMaxStreamMarkers);
  if (d.analog.size() > kMaxAnalogChannels)
    return fmt::format("analog has {} channels; at most {} are recorded", d.analog.size(), kMaxAnalogChannels);
  for (std::size_t c = 0; c < d.analog.size(); ++c) {
    const double rate = d.analog[c].rate_hz;
    if (!InRange(rate, kMinStreamRateHz, kMaxAnalogRateHz))
      return fmt::format("analog[{}].rate_hz = {:g} (channel \"{}\") must be in [{:g}, {:g}] Hz", c, rate, d.analog[c].name,
                         kMinStreamRateHz, kMaxAnalogRateHz);
    if (rate / d.rate_hz > kMaxAnalogSamplesPerFrame)
      return fmt::format("analog[{}].rate_hz = {:g} (channel \"{}\") is more than {:g} samples per {:g} Hz frame", c, rate,
                         d.analog[c].name, kMaxAnalogSamplesPerFrame, d.rate_hz);
  }
  return {};
}

StreamShape::StreamShape(const StreamDescription& d) : markers_(d.marker_names.size()) {
  std::map<std::uint32_t, Device> devices;
  for (const auto& channel : d.analog) {
    Device& device = devices[channel.device_id];
    ++device.channels;
    // Rates the description checks bound; an unchecked one (NaN, 1e300) allows the floor only.
    const double per_frame = d.rate_hz > 0 && std::isfinite(channel.rate_hz / d.rate_hz)
                                 ? std::min(channel.rate_hz / d.rate_hz, kMaxAnalogSamplesPerFrame)
                                 : 0.0;
    device.max_samples = std::max<std::uint64_t>(device.max_samples,
                                                 8 * static_cast<std::uint64_t>(std::ceil(std::max(0.0, per_frame))) + 64);
  }
  devices_.assign(devices.begin(), devices.end());
}

std::string StreamShape::BlockProblem(const AnalogBlock& block) const {
  const auto it = std::lower_bound(devices_.begin(), devices_.end(), block.device_id,
                                   [](const auto& entry, std::uint32_t id) { return entry.first < id; });
  if (it == devices_.end() || it->first != block.device_id)
    return fmt::format("analog device {} was not announced by the stream", block.device_id);
  if (block.channel_count != it->second.channels)
    return fmt::format("analog device {} sent {} channels, the stream announced {}", block.device_id,
                       block.channel_count, it->second.channels);
  if (block.samples_per_channel > it->second.max_samples)
    return fmt::format("analog device {} sent {} samples per channel in one frame, at most {} fit its rate",
                       block.device_id, block.samples_per_channel, it->second.max_samples);
  if (block.samples.size() != static_cast<std::uint64_t>(block.channel_count) * block.samples_per_channel)
    return fmt::format("analog device {} sent {} values for {} channels × {} samples", block.device_id,
                       block.samples.size(), block.channel_count, block.samples_per_channel);
  return {};
}

std::string StreamShape::Problem(const Frame& frame) const {
  if (frame.positions.size() != 3 * markers_)
    return fmt::format("frame {} carries {} coordinates, the stream announced {} markers (3 each)", frame.frame_number,
                       frame.positions.size(), markers_);
  if (!frame.residuals.empty() && frame.residuals.size() != markers_)
    return fmt::format("frame {} carries {} residuals for {} markers", frame.frame_number, frame.residuals.size(),
                       markers_);
  // At most one block per announced device: checked first, so what follows is bounded by the
  // description, not by what the frame claims.
  if (frame.analog.size() > devices_.size())
    return fmt::format("frame {} carries {} analog blocks, the stream announced {} devices", frame.frame_number,
                       frame.analog.size(), devices_.size());
  std::vector<std::uint32_t> ids;
  ids.reserve(frame.analog.size());
  for (const AnalogBlock& block : frame.analog) {
    if (std::string why = BlockProblem(block); !why.empty()) return fmt::format("frame {}: {}", frame.frame_number, why);
    ids.push_back(block.device_id);
  }
  std::sort(ids.begin(), ids.end());
  if (const auto twice = std::adjacent_find(ids.begin(), ids.end()); twice != ids.end())
    return fmt::format("frame {} carries analog device {} twice", frame.frame_number, *twice);
  return {};
}

std::unique_ptr<MarkerSource> OpenSource(const std::string& url) {
  if (io::StartsWith(url, "qtm://")) return std::make_unique<qtm::QtmClient>(qtm::QtmClientOptions::FromUrl(url));
  if (io::StartsWith(url, "replay://")) return std::make_unique<ReplaySource>(ParseReplayUrl(url));
  if (io::StartsWith(url, "usb://"))
    return std::make_unique<UsbSource>(std::make_unique<LibusbTransport>(), ParseUsbUrl(url));
  UnknownScheme(url);
}

void CheckSourceUrl(const std::string& url) {
  // The same parsers OpenSource uses, so the two can never disagree about a URL.
  if (io::StartsWith(url, "qtm://")) return static_cast<void>(qtm::QtmClientOptions::FromUrl(url));
  if (io::StartsWith(url, "replay://")) return static_cast<void>(ParseReplayUrl(url));
  if (io::StartsWith(url, "usb://")) return static_cast<void>(ParseUsbUrl(url));
  UnknownScheme(url);
}

}  // namespace facecap::acq

#include "acquisition/usb/usb_source.h"

#include <algorithm>
#include <charconv>
#include <cstdio>

#include "core/error.h"
#include "core/log.h"
#include "core/options.h"

namespace facecap::acq {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t NowNs() {
  // steady_clock is CLOCK_MONOTONIC on Linux, the clock Frame::received_ns promises.
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

std::string DeviceId(std::uint16_t vendor_id, std::uint16_t product_id) {
  char text[16];
  std::snprintf(text, sizeof text, "%04x:%04x", vendor_id, product_id);
  return text;
}

bool ParseHexId(std::string_view text, std::uint16_t& out) {
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) text.remove_prefix(2);
  if (text.empty() || text.size() > 4) return false;
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
  if (ec != std::errc() || end != text.data() + text.size()) return false;
  out = static_cast<std::uint16_t>(value);
  return true;
}

SourceEvent::Kind EventKindOf(usb::EventKind kind) {
  switch (kind) {
    case usb::EventKind::kCaptureStarted: return SourceEvent::Kind::kCaptureStarted;
    case usb::EventKind::kCaptureStopped: return SourceEvent::Kind::kCaptureStopped;
    case usb::EventKind::kOther: break;
  }
  return SourceEvent::Kind::kOther;
}

}  // namespace

void UsbSourceOptions::Check() const {
  const char* owner = "UsbSourceOptions";
  using std::chrono::milliseconds;
  CheckOption(queue_capacity >= 1, owner, "queue_capacity", queue_capacity, "must be >= 1");
  CheckOption(transfer_bytes >= 64 && transfer_bytes <= (1u << 20), owner, "transfer_bytes", transfer_bytes,
              "must be in [64, 1048576]");
  CheckOption(read_timeout >= milliseconds(1) && read_timeout <= milliseconds(10000), owner, "read_timeout",
              read_timeout.count(), "must be in [1, 10000] ms");
  CheckOption(stall_after >= milliseconds(1), owner, "stall_after", stall_after.count(), "must be >= 1 ms");
  CheckOption(description_timeout >= milliseconds(1), owner, "description_timeout", description_timeout.count(),
              "must be >= 1 ms");
  CheckOption(reconnect_initial >= milliseconds(1), owner, "reconnect_initial", reconnect_initial.count(),
              "must be >= 1 ms");
  CheckOption(reconnect_max >= reconnect_initial, owner, "reconnect_max", reconnect_max.count(),
              "must be >= reconnect_initial");
  CheckOption(max_consecutive_errors >= 1, owner, "max_consecutive_errors", max_consecutive_errors, "must be >= 1");
}

UsbSourceOptions ParseUsbUrl(const std::string& url) {
  const std::string_view scheme = "usb://";
  UsbSourceOptions options;
  std::string_view rest(url);
  const auto colon = rest.size() > scheme.size() ? rest.find(':', scheme.size()) : std::string_view::npos;
  if (rest.substr(0, scheme.size()) != scheme || colon == std::string_view::npos ||
      !ParseHexId(rest.substr(scheme.size(), colon - scheme.size()), options.vendor_id) ||
      !ParseHexId(rest.substr(colon + 1), options.product_id))
    throw OptionsError("USB source URL '" + url + "' must be usb://VID:PID with hexadecimal ids, e.g. usb://1209:face");
  return options;
}

UsbSource::UsbSource(std::unique_ptr<UsbTransport> transport, UsbSourceOptions options)
    : transport_(std::move(transport)),
      options_(options),
      channel_(options_.queue_capacity, SourceChannel::WhenFull::kDropOldest) {
  FACECAP_CHECK(transport_ != nullptr);
  options_.Check();
}

UsbSource::~UsbSource() { Stop(); }

void UsbSource::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  channel_.Open();
  SetState(SourceState::kConnecting, "opening USB device " + DeviceId(options_.vendor_id, options_.product_id));
  thread_ = std::thread([this] { Run(); });
}

void UsbSource::Stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  channel_.Close();  // wakes the I/O thread's sleeps and every consumer
  thread_.join();
  SetState(SourceState::kFinished, "stopped");
}

std::optional<Frame> UsbSource::NextFrame(std::chrono::milliseconds timeout) { return channel_.NextFrame(timeout); }

std::vector<SourceEvent> UsbSource::TakeEvents() { return channel_.TakeEvents(); }

SourceStatus UsbSource::status() const {
  SourceStatus status = channel_.status();
  std::lock_guard lock(mutex_);
  const std::int64_t since = NowNs() - 1'000'000'000;
  status.rate_hz = static_cast<double>(std::count_if(arrivals_ns_.begin(), arrivals_ns_.end(),
                                                     [&](std::int64_t t) { return t >= since; }));
  return status;
}

StreamDescription UsbSource::description() const {
  std::lock_guard lock(mutex_);
  return description_;
}

UsbSourceStats UsbSource::stats() const {
  UsbSourceStats stats;
  {
    std::lock_guard lock(mutex_);
    stats = stats_;
  }
  stats.queue_drops = channel_.queue_drops();
  return stats;
}

void UsbSource::SetState(SourceState state, const std::string& message) {
  if (channel_.state() != state)
    Log().info("USB {}: {} ({})", DeviceId(options_.vendor_id, options_.product_id), ToString(state), message);
  channel_.SetState(state, message);
}

void UsbSource::PushEvent(SourceEvent::Kind kind, const std::string& text) { channel_.PushEvent(kind, text, NowNs()); }

bool UsbSource::Sleep(std::chrono::milliseconds duration) {
  return channel_.SleepUntil(std::chrono::steady_clock::now() + duration) && !stop_;
}

void UsbSource::Run() {
  // The thread boundary: nothing may escape (std::terminate), so everything becomes status.
  try {
    RunLoop();
  } catch (const std::exception& error) {
    SetState(SourceState::kDisconnected, std::string("USB source stopped: ") + error.what());
  } catch (...) {
    SetState(SourceState::kDisconnected, "USB source stopped: unknown error");
  }
  transport_->Close();
}

void UsbSource::RunLoop() {
  std::vector<std::uint8_t> buffer(options_.transfer_bytes);
  if (!OpenWithBackoff(false)) return;
  while (!stop_) {
    switch (ReadOnce(buffer)) {
      case ReadOutcome::kContinue: break;
      case ReadOutcome::kStop: return;
      case ReadOutcome::kReopen: {
        transport_->Close();
        parser_.Reset();  // the rest of a half-received record will never come
        SetState(SourceState::kDisconnected, reopen_reason_);
        PushEvent(SourceEvent::Kind::kConnectionLost, reopen_reason_);
        if (!OpenWithBackoff(true)) return;
        {
          std::lock_guard lock(mutex_);
          ++stats_.reconnects;
        }
        PushEvent(SourceEvent::Kind::kReconnected, "USB device " + DeviceId(options_.vendor_id, options_.product_id) + " is back");
        break;
      }
    }
  }
}

bool UsbSource::OpenWithBackoff(bool reconnect) {
  const std::string id = DeviceId(options_.vendor_id, options_.product_id);
  auto delay = options_.reconnect_initial;
  while (!stop_) {
    if (transport_->Open(options_.vendor_id, options_.product_id)) {
      opened_at_ = last_data_ = Clock::now();
      description_requested_ = false;
      consecutive_errors_ = 0;
      reconnecting_ = reconnect;
      if (options_.send_start_command) {
        // Devices without a bulk OUT endpoint stream on their own; a failed write is not an error.
        const std::vector<std::uint8_t> command = usb::EncodeCommand(usb::Command::kStartStreaming);
        transport_->Write(command, options_.read_timeout);
      }
      if (!reconnect) SetState(SourceState::kConnecting, "opened " + id + "; waiting for its stream description");
      return true;
    }
    const std::string why = transport_->last_error() + "; retrying (every " + std::to_string(delay.count()) + " ms)";
    SetState(reconnect ? SourceState::kDisconnected : SourceState::kConnecting, why);
    // At least the initial delay between attempts, so a device that is present but refuses to
    // open cannot turn this into a busy loop; hot-plug arrival may end the rest of it early.
    if (!Sleep(options_.reconnect_initial)) return false;
    for (auto left = delay - options_.reconnect_initial; left.count() > 0 && !stop_;) {
      const auto slice = std::min(left, std::chrono::milliseconds(100));
      if (transport_->WaitForDevice(slice)) break;
      left -= slice;
    }
    delay = std::min(delay * 2, options_.reconnect_max);
  }
  return false;
}

UsbSource::ReadOutcome UsbSource::ReadOnce(std::vector<std::uint8_t>& buffer) {
  const TransferResult result = transport_->BulkRead(buffer, options_.read_timeout);
  const auto now = Clock::now();
  if (result.bytes > 0) {
    transfer_received_ns_ = NowNs();
    last_data_ = now;
    consecutive_errors_ = 0;
    parser_.Feed(std::span(buffer.data(), std::min(result.bytes, buffer.size())));
    {
      std::lock_guard lock(mutex_);
      stats_.bytes_read += result.bytes;
      ++stats_.transfers;
    }
    HandleRecords();
  }
  using Status = TransferResult::Status;
  switch (result.status) {
    case Status::kOk: return ReadOutcome::kContinue;
    case Status::kTimeout: {
      SourceState state;
      {
        std::lock_guard lock(mutex_);
        if (result.bytes == 0) ++stats_.timeouts;
      }
      state = channel_.state();
      if (state == SourceState::kStreaming && now - last_data_ >= options_.stall_after)
        SetState(SourceState::kStalled,
                 "no data from the device for " +
                     std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(now - last_data_).count()) + " ms");
      if (!have_description_ && !description_requested_ && now - opened_at_ >= options_.description_timeout) {
        description_requested_ = true;
        Log().warn("USB: no stream description after {} ms; asking the device to send it", options_.description_timeout.count());
        transport_->Write(usb::EncodeCommand(usb::Command::kSendDescription), options_.read_timeout);
      }
      return ReadOutcome::kContinue;
    }
    case Status::kStall:
      if (transport_->ClearHalt()) {
        std::lock_guard lock(mutex_);
        ++stats_.stalls_cleared;
        return ReadOutcome::kContinue;
      }
      reopen_reason_ = "bulk IN endpoint stalled and clearing it failed: " + transport_->last_error();
      break;
    case Status::kNoDevice:
      reopen_reason_ = "USB device " + DeviceId(options_.vendor_id, options_.product_id) + " disconnected";
      return ReadOutcome::kReopen;
    case Status::kError:
      reopen_reason_ = result.message;
      break;
  }
  // A failed clear-halt or another transfer error: retry a few times, then re-open the device.
  Log().warn("USB: {}", reopen_reason_);
  if (++consecutive_errors_ >= options_.max_consecutive_errors) return ReadOutcome::kReopen;
  return Sleep(std::chrono::milliseconds(10)) ? ReadOutcome::kContinue : ReadOutcome::kStop;
}

void UsbSource::HandleRecords() {
  while (std::optional<usb::RawRecord> record = parser_.Next()) {
    std::string error;
    switch (record->type) {
      case usb::RecordType::kDescription: {
        const auto decoded = usb::DecodeDescription(record->payload, &error);
        if (!decoded) break;
        StreamDescription description;
        description.rate_hz = decoded->rate_hz;
        description.marker_names = decoded->marker_names;
        description.unlabelled = decoded->unlabelled;
        for (const std::string& name : decoded->analog_names)
          description.analog.push_back({name, "", decoded->analog_rate_hz, 0});
        marker_count_ = decoded->marker_names.size();
        analog_count_ = decoded->analog_names.size();
        std::lock_guard lock(mutex_);
        if (have_description_ && (description_.marker_names != description.marker_names || description_.rate_hz != description.rate_hz))
          Log().warn("USB: the device changed its stream description ({} markers at {} Hz now)", marker_count_,
                     description.rate_hz);
        description_ = std::move(description);
        have_description_ = true;
        break;
      }
      case usb::RecordType::kFrame: HandleFrame(record->payload); continue;
      case usb::RecordType::kEvent: {
        const auto decoded = usb::DecodeEvent(record->payload, &error);
        if (decoded) PushEvent(EventKindOf(decoded->kind), decoded->text);
        break;
      }
      case usb::RecordType::kCommand: break;  // host → device only; a device echoing it is harmless
    }
    if (!error.empty()) {
      Log().warn("USB: dropped a {} record: {}", usb::ToString(record->type), error);
      std::lock_guard lock(mutex_);
      ++stats_.malformed_records;
    }
  }
  const usb::ParserStats& parsed = parser_.stats();
  std::lock_guard lock(mutex_);
  stats_.crc_errors = parsed.crc_errors;
  stats_.header_errors = parsed.header_errors;
  stats_.skipped_bytes = parsed.skipped_bytes;
}

void UsbSource::HandleFrame(const std::vector<std::uint8_t>& payload) {
  std::string error;
  std::optional<usb::FrameRecord> record = usb::DecodeFrame(payload, &error);
  if (record && !have_description_) error = "frame before the stream description";
  if (record && error.empty() && !description_.unlabelled && record->marker_count() != marker_count_)
    error = "frame has " + std::to_string(record->marker_count()) + " markers, the description " + std::to_string(marker_count_);
  if (record && error.empty() && record->analog_channel_count != 0 && record->analog_channel_count != analog_count_)
    error = "frame has " + std::to_string(record->analog_channel_count) + " analog channels, the description " +
            std::to_string(analog_count_);
  if (!error.empty()) {
    Log().warn("USB: dropped a frame record: {}", error);
    std::lock_guard lock(mutex_);
    ++stats_.malformed_records;
    return;
  }
  std::uint64_t gap = 0;
  if (last_frame_number_) {
    if (record->frame_number > *last_frame_number_)
      gap = record->frame_number - *last_frame_number_ - 1;
    else
      Log().warn("USB: frame counter went back from {} to {} (device restarted?)", *last_frame_number_, record->frame_number);
  }
  last_frame_number_ = record->frame_number;

  Frame frame;
  frame.frame_number = record->frame_number;
  frame.timestamp_us = static_cast<std::int64_t>(record->timestamp_us);
  frame.received_ns = transfer_received_ns_;
  frame.positions = std::move(record->positions);
  frame.residuals.assign(frame.positions.size() / 3, -1.0f);  // the protocol carries no residuals
  if (record->analog_channel_count > 0) {
    AnalogBlock block;
    block.first_sample = record->analog_first_sample;
    block.channel_count = record->analog_channel_count;
    block.samples_per_channel = record->samples_per_channel;
    block.samples = std::move(record->analog);
    frame.analog.push_back(std::move(block));
  }
  const bool reconnected = std::exchange(reconnecting_, false);
  const std::int64_t now = NowNs();
  {
    std::lock_guard lock(mutex_);
    arrivals_ns_.push_back(now);
    while (!arrivals_ns_.empty() && arrivals_ns_.front() < now - 1'000'000'000) arrivals_ns_.pop_front();
  }
  // Dropping the oldest when full keeps a live view current; the recorder sees it as a gap.
  SourceState state = SourceState::kStreaming;
  const double latency_ms = static_cast<double>(now - frame.received_ns) / 1e6;
  channel_.Push(std::move(frame), [&](SourceStatus& status) {
    state = status.state;
    status.frames_dropped += gap;
    ++status.frames_received;
    status.latency_ms = latency_ms;
  });
  if (state != SourceState::kStreaming)
    SetState(SourceState::kStreaming, reconnected ? "streaming again after reconnecting" : "streaming");
}

}  // namespace facecap::acq

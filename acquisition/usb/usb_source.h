#pragma once
// MarkerSource for "usb://VID:PID": a device speaking docs/usb-protocol.md over any UsbTransport
// (LibusbTransport for hardware, SimulatedUsbDevice in tests and demos).
//
// The I/O thread opens the device, sends "start streaming" (ignored by devices without a bulk
// OUT endpoint), reads bulk transfers into the incremental parser and queues decoded frames.
// Its state machine, reported through status() and TakeEvents():
//   kConnecting   until the device opens and its description record has arrived (retried with
//                 backoff while the device is absent)
//   kStreaming    frames arriving
//   kStalled      no bytes for `stall_after` (reads keep going; back to kStreaming on data)
//   kDisconnected the device went away: event kConnectionLost, then re-open attempts with
//                 exponential backoff; on success event kReconnected and kStreaming again
// Endpoint stalls are cleared (ClearHalt) and counted; frame-number gaps (including frames lost
// while unplugged) count as frames_dropped, as do frames pushed out of a full queue. Nothing
// thrown inside the thread escapes it: an unexpected exception ends the thread in kDisconnected
// with the message.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "acquisition/marker_source.h"
#include "acquisition/usb/usb_framing.h"
#include "acquisition/usb/usb_transport.h"

namespace facecap::acq {

struct UsbSourceOptions {
  std::uint16_t vendor_id = 0x1209;
  std::uint16_t product_id = 0xFACE;
  std::size_t queue_capacity = 4096;                  // frames; the oldest is dropped when full
  std::size_t transfer_bytes = 16384;                 // buffer of one bulk read
  std::chrono::milliseconds read_timeout{50};         // one bulk read; bounds Stop() latency too
  std::chrono::milliseconds stall_after{500};         // no data this long → kStalled
  std::chrono::milliseconds description_timeout{1000};  // then ask the device to resend it
  std::chrono::milliseconds reconnect_initial{20};    // first re-open delay, doubling …
  std::chrono::milliseconds reconnect_max{1000};      // … up to this
  int max_consecutive_errors = 5;                     // failed reads/clear-halts before re-opening
  bool send_start_command = true;
  // Throws OptionsError naming the field and rule.
  void Check() const;
};

// Parses "usb://VID:PID" (hex, e.g. usb://1209:face) into options (other fields default).
// Throws OptionsError naming the URL and the expected form.
UsbSourceOptions ParseUsbUrl(const std::string& url);

// Counters beyond SourceStatus, for diagnostics and tests.
struct UsbSourceStats {
  std::uint64_t bytes_read = 0;
  std::uint64_t transfers = 0;
  std::uint64_t timeouts = 0;          // reads that returned no data in read_timeout
  std::uint64_t stalls_cleared = 0;
  std::uint64_t reconnects = 0;        // successful re-opens after a disconnect
  std::uint64_t crc_errors = 0;        // from the parser
  std::uint64_t header_errors = 0;
  std::uint64_t skipped_bytes = 0;
  std::uint64_t malformed_records = 0; // good CRC but a payload that does not decode/match
  std::uint64_t queue_drops = 0;       // frames pushed out of a full queue (also in frames_dropped)
};

class UsbSource : public MarkerSource {
 public:
  // Checks options (throws OptionsError); `transport` must not be null. Does not touch the device.
  UsbSource(std::unique_ptr<UsbTransport> transport, UsbSourceOptions options);
  ~UsbSource() override;  // Stop()
  UsbSource(const UsbSource&) = delete;
  UsbSource& operator=(const UsbSource&) = delete;

  void Start() override;  // starts the I/O thread; a second call does nothing
  void Stop() override;   // joins within about read_timeout; queued frames stay readable
  std::optional<Frame> NextFrame(std::chrono::milliseconds timeout) override;
  std::vector<SourceEvent> TakeEvents() override;
  SourceStatus status() const override;
  StreamDescription description() const override;
  UsbSourceStats stats() const;

 private:
  enum class ReadOutcome { kContinue, kReopen, kStop };
  void Run();
  void RunLoop();
  bool OpenWithBackoff(bool reconnect);
  ReadOutcome ReadOnce(std::vector<std::uint8_t>& buffer);
  void HandleRecords();
  void HandleFrame(const std::vector<std::uint8_t>& payload);
  void SetState(SourceState state, const std::string& message);
  void PushEvent(SourceEvent::Kind kind, const std::string& text);
  bool Sleep(std::chrono::milliseconds duration);  // false when stopping

  std::unique_ptr<UsbTransport> transport_;
  UsbSourceOptions options_;
  std::thread thread_;
  std::atomic<bool> stop_{false};

  SourceChannel channel_;     // frames (the oldest dropped when full), events, status
  mutable std::mutex mutex_;  // guards everything below
  StreamDescription description_;
  bool have_description_ = false;
  UsbSourceStats stats_;
  std::deque<std::int64_t> arrivals_ns_;  // for the measured rate over the last second

  // Touched only by the I/O thread.
  usb::FrameParser parser_;
  std::string reopen_reason_;
  int consecutive_errors_ = 0;
  bool reconnecting_ = false;
  std::int64_t transfer_received_ns_ = 0;
  std::optional<std::uint32_t> last_frame_number_;
  std::size_t marker_count_ = 0, analog_count_ = 0;
  std::chrono::steady_clock::time_point last_data_{}, opened_at_{};
  bool description_requested_ = false;
};

}  // namespace facecap::acq

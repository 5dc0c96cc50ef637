#pragma once
// A UsbTransport that is a device: it serves a core::Take in the facecap USB framing
// (docs/usb-protocol.md) at the take's frame rate, with faults a real cable and firmware produce,
// so UsbSource's recovery paths are tested without hardware. Every random choice comes from
// `options.seed`.
//
// The device sends its description record on every Open(), then one frame record per take row
// (frame number = take.first_frame + row, timestamp = row / rate), paced by the steady clock
// (or as fast as it is read with speed = 0). After the last row it falls silent (reads time out)
// unless `loop` is set, in which case rows repeat with frame numbers that keep counting.
//
// Thread-safety: the UsbTransport calls come from one thread (the source's); the fault-injection
// calls and counters may be used from any thread meanwhile.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "acquisition/usb/usb_transport.h"
#include "core/take.h"

namespace facecap::acq {

struct SimulatedUsbDeviceOptions {
  std::uint16_t vendor_id = 0x1209;
  std::uint16_t product_id = 0xFACE;
  std::uint64_t seed = 1;
  double speed = 1.0;                     // × real time; 0 = a frame whenever the host reads
  bool loop = false;
  std::size_t max_transfer_bytes = 512;   // at most this many bytes per BulkRead (a USB 2 packet)
  double short_read_probability = 0.0;    // a read returns a random shorter prefix (splits records)
  double corrupt_probability = 0.0;       // a frame record gets one byte flipped (CRC error)
  // Throws OptionsError naming the field.
  void Check() const;
};

class SimulatedUsbDevice : public UsbTransport {
 public:
  // Throws OptionsError for bad options, Error when the take cannot be framed (no rate, more
  // markers than the protocol allows, analog channels at different rates).
  SimulatedUsbDevice(core::Take take, SimulatedUsbDeviceOptions options = {});

  // A deterministic take for demos and tests: `markers` markers moving on smooth curves
  // (seeded), every `missing_every`-th sample missing (0 = none), and `analog_channels` channels
  // at `analog_per_frame` samples per frame.
  static core::Take SyntheticTake(int markers, std::int64_t frames, double rate_hz, std::uint64_t seed,
                                  int analog_channels = 0, int analog_per_frame = 0, int missing_every = 0);

  // UsbTransport ----------------------------------------------------------------------------
  std::vector<UsbDeviceInfo> Enumerate() override;
  bool Open(std::uint16_t vendor_id, std::uint16_t product_id) override;
  TransferResult BulkRead(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override;
  TransferResult Write(std::span<const std::uint8_t> bytes, std::chrono::milliseconds timeout) override;
  bool ClearHalt() override;
  void Close() override;
  bool WaitForDevice(std::chrono::milliseconds timeout) override;
  std::string last_error() const override;

  // Fault injection (any thread) --------------------------------------------------------------
  // The next read reports a halted endpoint, and keeps doing so until ClearHalt().
  void InjectStall();
  // The cable is pulled: reads give kNoDevice, Enumerate() no longer lists the device and Open()
  // fails until `down_for` has passed. Exactly `frames_lost` rows after the last one the host
  // received whole are skipped (the tracker kept running), which the host must count as dropped.
  void Unplug(std::chrono::milliseconds down_for, std::uint32_t frames_lost);
  // The device sends nothing for `silent_for` (reads time out); the stream resumes without loss.
  void GoSilent(std::chrono::milliseconds silent_for);
  // The next `count` frame records each get one byte flipped.
  void CorruptNextFrames(int count);

  // Counters (any thread) ---------------------------------------------------------------------
  std::uint64_t frames_sent() const;      // frame records put on the wire (corrupted ones included)
  std::uint64_t frames_corrupted() const;
  std::uint64_t opens() const;
  bool finished() const;                  // the last row has been sent (never with loop)
  const core::Take& take() const { return take_; }

 private:
  using Clock = std::chrono::steady_clock;
  void UpdatePlugLocked(Clock::time_point now);
  // Appends the records due at `now` to pending_; returns when the next one is due.
  Clock::time_point ProduceLocked(Clock::time_point now);
  std::vector<std::uint8_t> EncodeRowLocked(std::int64_t index);
  void QueueDescriptionLocked();
  void QueueLocked(const std::vector<std::uint8_t>& bytes);
  // Drops the FIFO; the next frame sent is the first one the host has not wholly received.
  void FlushLocked();

  core::Take take_;
  SimulatedUsbDeviceOptions options_;
  double analog_rate_hz_ = 0.0;
  int analog_per_frame_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable changed_;  // fault injection wakes a blocked read
  std::mt19937_64 rng_;
  bool plugged_ = true, open_ = false, stalled_ = false, streaming_ = true;
  Clock::time_point replug_at_{}, silent_until_{};
  std::deque<std::uint8_t> pending_;  // bytes on the device's side of the pipe
  // Frame records not yet wholly read (stream offset of their end, row index), so an unplug or
  // close loses exactly the frames the fault says, not whatever happened to sit in the FIFO.
  std::deque<std::pair<std::uint64_t, std::int64_t>> pending_frames_;
  std::uint64_t produced_bytes_ = 0, delivered_bytes_ = 0;
  std::int64_t next_index_ = 0;       // running row counter (grows across loops)
  std::int64_t anchor_index_ = 0;     // pacing: row anchor_index_ was due at anchor_time_
  Clock::time_point anchor_time_{};
  int corrupt_next_ = 0;
  std::uint64_t frames_sent_ = 0, frames_corrupted_ = 0, opens_ = 0;
  std::string last_error_;
};

}  // namespace facecap::acq

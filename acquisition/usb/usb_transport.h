#pragma once
// The seam between UsbSource and a USB stack: just the few calls a bulk-streaming device needs,
// so the source's state machine runs unchanged over libusb (LibusbTransport) or over a simulated
// device with injected faults (SimulatedUsbDevice).
//
// Threading: a transport is driven by one thread (the source's I/O thread). Implementations may
// offer extra thread-safe controls of their own (the simulator's fault injection).
// Nothing here throws for device conditions; results and last_error() say what happened.
#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace facecap::acq {

struct UsbDeviceInfo {
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::uint8_t bus = 0;
  std::uint8_t address = 0;
  std::string manufacturer;  // string descriptors; empty when not readable (permissions)
  std::string product;
  std::string serial;
  std::string known_name;    // from KnownUsbDevices(), empty when not a known device
};

struct TransferResult {
  enum class Status {
    kOk,        // `bytes` transferred (a short read is still kOk)
    kTimeout,   // nothing more within the timeout; `bytes` may still be > 0 (partial transfer)
    kStall,     // endpoint halted: call ClearHalt() before reading again
    kNoDevice,  // unplugged: Close(), then Open() again once it is back
    kError,     // anything else (message says what)
  };
  Status status = Status::kOk;
  std::size_t bytes = 0;
  std::string message;
  bool ok() const { return status == Status::kOk; }
};
const char* ToString(TransferResult::Status status);

class UsbTransport {
 public:
  virtual ~UsbTransport() = default;
  // Devices currently attached (all of them, not only facecap ones).
  virtual std::vector<UsbDeviceInfo> Enumerate() = 0;
  // Opens the first device with this VID:PID and claims its streaming interface. False (with
  // last_error()) when absent, not permitted or without a bulk IN endpoint.
  virtual bool Open(std::uint16_t vendor_id, std::uint16_t product_id) = 0;
  // One bulk IN transfer into `buffer`, waiting at most `timeout` (clamped to >= 1 ms).
  virtual TransferResult BulkRead(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) = 0;
  // One bulk OUT transfer (commands). kError when the device has no OUT endpoint.
  virtual TransferResult Write(std::span<const std::uint8_t> bytes, std::chrono::milliseconds timeout) = 0;
  // Clears a halted IN endpoint after kStall. False when that failed too.
  virtual bool ClearHalt() = 0;
  // Releases the interface and the handle; idempotent.
  virtual void Close() = 0;
  // Waits up to `timeout` for a sign that the device may be back (hot-plug arrival, or simply the
  // time passing when the stack cannot tell). True when an Open() is worth trying now.
  virtual bool WaitForDevice(std::chrono::milliseconds timeout) = 0;
  // Text of the last failure (Open, ClearHalt), for status messages.
  virtual std::string last_error() const = 0;
};

}  // namespace facecap::acq

#pragma once
// UsbTransport over libusb-1.0 (the only file that includes libusb.h is the .cpp, so libusb stays
// a private dependency of facecap_acquisition).
//
// Each transport owns its libusb context (one per transport, so two sources or a source and
// `facecap devices` never share state). Open() claims the first interface that has a bulk IN
// endpoint — vendor-specific (class 0xFF) interfaces preferred — detaching a kernel driver that
// holds it (and re-attaching it on Close()). When the platform supports hot-plug, arrival and
// departure of the opened VID:PID are watched so WaitForDevice() returns as soon as it is back.
#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "acquisition/usb/usb_transport.h"

namespace facecap::acq {

// A device facecap knows by VID:PID.
struct KnownUsbDevice {
  std::uint16_t vendor_id;
  std::uint16_t product_id;
  const char* name;
  bool facecap_framing;  // speaks docs/usb-protocol.md (can be opened as usb://VID:PID)
};
// The table of known devices (for `facecap devices` and error messages).
std::span<const KnownUsbDevice> KnownUsbDevices();
// nullptr when the VID:PID is not in the table.
const KnownUsbDevice* FindKnownUsbDevice(std::uint16_t vendor_id, std::uint16_t product_id);

// Every attached USB device with VID, PID, bus, address and (when the device can be opened for
// reading its string descriptors) manufacturer, product and serial. Never throws: a system without
// USB (a container without /dev/bus/usb) gives an empty list and, when `error` is given, the reason.
std::vector<UsbDeviceInfo> ListUsbDevices(std::string* error = nullptr);

class LibusbTransport : public UsbTransport {
 public:
  struct Options {
    int interface_number = -1;          // -1 = first interface with a bulk IN endpoint
    bool detach_kernel_driver = true;   // detach a kernel driver bound to that interface
    bool watch_hotplug = true;          // use libusb hot-plug callbacks when supported
  };
  LibusbTransport();
  explicit LibusbTransport(Options options);
  ~LibusbTransport() override;
  LibusbTransport(const LibusbTransport&) = delete;
  LibusbTransport& operator=(const LibusbTransport&) = delete;

  std::vector<UsbDeviceInfo> Enumerate() override;
  bool Open(std::uint16_t vendor_id, std::uint16_t product_id) override;
  TransferResult BulkRead(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) override;
  TransferResult Write(std::span<const std::uint8_t> bytes, std::chrono::milliseconds timeout) override;
  bool ClearHalt() override;
  void Close() override;
  bool WaitForDevice(std::chrono::milliseconds timeout) override;
  std::string last_error() const override { return last_error_; }

  // The endpoints found by Open() (0 when none).
  std::uint8_t in_endpoint() const { return in_endpoint_; }
  std::uint8_t out_endpoint() const { return out_endpoint_; }
  bool hotplug_supported() const { return hotplug_handle_ != 0; }

 private:
  struct Impl;  // libusb pointers, kept out of this header
  void RegisterHotplug(std::uint16_t vendor_id, std::uint16_t product_id);

  Options options_;
  std::unique_ptr<Impl> impl_;
  std::string last_error_;
  int interface_ = -1;
  bool detached_driver_ = false;
  std::uint8_t in_endpoint_ = 0, out_endpoint_ = 0;
  int hotplug_handle_ = 0;
  std::atomic<bool> arrived_{false};  // set from the hot-plug callback
};

}  // namespace facecap::acq

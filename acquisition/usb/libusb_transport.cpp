#include "acquisition/usb/libusb_transport.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <thread>

#include <libusb.h>

#include "core/log.h"

namespace facecap::acq {
namespace {

// pid.codes (VID 0x1209) hosts open-hardware PIDs; 0xFACE is the development placeholder of the
// facecap reference device until a PID is registered for it.
constexpr std::array<KnownUsbDevice, 1> kKnownDevices{{
    {0x1209, 0xFACE, "facecap reference tracker / sync box", true},
}};

std::string Hex4(unsigned value) {
  char text[8];
  std::snprintf(text, sizeof text, "%04x", value & 0xffffu);
  return text;
}

std::string LibusbMessage(const char* what, int code) {
  return std::string(what) + ": " + libusb_error_name(code) + " (" + libusb_strerror(static_cast<libusb_error>(code)) + ")";
}

unsigned TimeoutMs(std::chrono::milliseconds timeout) {
  // libusb treats 0 as "wait forever"; the seam promises bounded waits.
  return static_cast<unsigned>(std::clamp<std::int64_t>(timeout.count(), 1, 600'000));
}

std::string ReadString(libusb_device_handle* handle, std::uint8_t index) {
  if (index == 0) return {};
  unsigned char text[256];
  const int n = libusb_get_string_descriptor_ascii(handle, index, text, sizeof text);
  return n > 0 ? std::string(reinterpret_cast<char*>(text), static_cast<std::size_t>(n)) : std::string();
}

std::vector<UsbDeviceInfo> ListDevices(libusb_context* context, bool read_strings) {
  std::vector<UsbDeviceInfo> devices;
  libusb_device** list = nullptr;
  const ssize_t count = libusb_get_device_list(context, &list);
  if (count < 0) {
    Log().warn("USB: {}", LibusbMessage("libusb_get_device_list", static_cast<int>(count)));
    return devices;
  }
  for (ssize_t i = 0; i < count; ++i) {
    libusb_device_descriptor descriptor{};
    if (libusb_get_device_descriptor(list[i], &descriptor) != LIBUSB_SUCCESS) continue;
    UsbDeviceInfo info;
    info.vendor_id = descriptor.idVendor;
    info.product_id = descriptor.idProduct;
    info.bus = libusb_get_bus_number(list[i]);
    info.address = libusb_get_device_address(list[i]);
    if (const KnownUsbDevice* known = FindKnownUsbDevice(info.vendor_id, info.product_id)) info.known_name = known->name;
    libusb_device_handle* handle = nullptr;
    // Opening may be refused (no udev rule); the strings are a courtesy, not a requirement.
    if (read_strings && libusb_open(list[i], &handle) == LIBUSB_SUCCESS) {
      info.manufacturer = ReadString(handle, descriptor.iManufacturer);
      info.product = ReadString(handle, descriptor.iProduct);
      info.serial = ReadString(handle, descriptor.iSerialNumber);
      libusb_close(handle);
    }
    devices.push_back(std::move(info));
  }
  libusb_free_device_list(list, 1);
  return devices;
}

}  // namespace

std::span<const KnownUsbDevice> KnownUsbDevices() { return kKnownDevices; }

const KnownUsbDevice* FindKnownUsbDevice(std::uint16_t vendor_id, std::uint16_t product_id) {
  for (const KnownUsbDevice& device : kKnownDevices)
    if (device.vendor_id == vendor_id && device.product_id == product_id) return &device;
  return nullptr;
}

std::vector<UsbDeviceInfo> ListUsbDevices(std::string* error) {
  libusb_context* context = nullptr;
  const int rc = libusb_init(&context);
  if (rc != LIBUSB_SUCCESS) {
    if (error) *error = LibusbMessage("libusb_init", rc) + "; is /dev/bus/usb available?";
    return {};
  }
  std::vector<UsbDeviceInfo> devices = ListDevices(context, true);
  libusb_exit(context);
  return devices;
}

const char* ToString(TransferResult::Status status) {
  switch (status) {
    case TransferResult::Status::kOk: return "ok";
    case TransferResult::Status::kTimeout: return "timeout";
    case TransferResult::Status::kStall: return "stall";
    case TransferResult::Status::kNoDevice: return "no device";
    case TransferResult::Status::kError: return "error";
  }
  return "?";
}

struct LibusbTransport::Impl {
  libusb_context* context = nullptr;
  libusb_device_handle* handle = nullptr;

  static int LIBUSB_CALL OnHotplug(libusb_context*, libusb_device*, libusb_hotplug_event event, void* user) {
    // Runs inside libusb's event handling: only flip a flag, never call back into libusb here.
    auto* self = static_cast<LibusbTransport*>(user);
    self->arrived_ = event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED;
    return 0;  // keep the callback registered
  }
};

LibusbTransport::LibusbTransport() : LibusbTransport(Options{}) {}

LibusbTransport::LibusbTransport(Options options) : options_(options), impl_(std::make_unique<Impl>()) {
  // libusb_init_context() only exists from 1.0.27; Debian 12 ships 1.0.26.
  const int rc = libusb_init(&impl_->context);
  if (rc != LIBUSB_SUCCESS) {
    impl_->context = nullptr;
    last_error_ = LibusbMessage("libusb_init", rc) + "; is /dev/bus/usb available?";
  }
}

LibusbTransport::~LibusbTransport() {
  Close();
  if (impl_->context) {
    if (hotplug_handle_ != 0) libusb_hotplug_deregister_callback(impl_->context, hotplug_handle_);
    libusb_exit(impl_->context);
  }
}

std::vector<UsbDeviceInfo> LibusbTransport::Enumerate() {
  if (!impl_->context) return {};
  return ListDevices(impl_->context, false);
}

void LibusbTransport::RegisterHotplug(std::uint16_t vendor_id, std::uint16_t product_id) {
  if (hotplug_handle_ != 0 || !options_.watch_hotplug || !libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG)) return;
  libusb_hotplug_callback_handle handle = 0;
  const int rc = libusb_hotplug_register_callback(
      impl_->context,
      static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED | LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT),
      static_cast<libusb_hotplug_flag>(0), vendor_id, product_id, LIBUSB_HOTPLUG_MATCH_ANY, &Impl::OnHotplug, this,
      &handle);
  if (rc == LIBUSB_SUCCESS)
    hotplug_handle_ = handle;
  else
    Log().debug("USB: hot-plug not available ({}); polling for re-plug", libusb_error_name(rc));
}

bool LibusbTransport::Open(std::uint16_t vendor_id, std::uint16_t product_id) {
  Close();
  if (!impl_->context) return false;  // last_error_ already says why
  RegisterHotplug(vendor_id, product_id);
  const std::string id = Hex4(vendor_id) + ":" + Hex4(product_id);
  libusb_device_handle* handle = libusb_open_device_with_vid_pid(impl_->context, vendor_id, product_id);
  if (!handle) {
    // The convenience call does not say why; a listing tells "absent" from "not permitted".
    bool present = false;
    for (const UsbDeviceInfo& info : Enumerate()) present |= info.vendor_id == vendor_id && info.product_id == product_id;
    last_error_ = present ? "USB device " + id + " is present but cannot be opened; check permissions (udev rule)"
                          : "USB device " + id + " not found";
    return false;
  }
  libusb_config_descriptor* config = nullptr;
  int rc = libusb_get_active_config_descriptor(libusb_get_device(handle), &config);
  if (rc != LIBUSB_SUCCESS) {
    last_error_ = LibusbMessage(("reading the configuration descriptor of " + id).c_str(), rc);
    libusb_close(handle);
    return false;
  }
  // Pick the streaming interface: vendor-specific with a bulk IN first, then any with a bulk IN.
  int chosen = -1;
  std::uint8_t in = 0, out = 0;
  for (int pass = 0; pass < 2 && chosen < 0; ++pass)
    for (int i = 0; i < config->bNumInterfaces && chosen < 0; ++i) {
      if (config->interface[i].num_altsetting < 1) continue;
      const libusb_interface_descriptor& alt = config->interface[i].altsetting[0];
      if (options_.interface_number >= 0 && alt.bInterfaceNumber != options_.interface_number) continue;
      if (pass == 0 && alt.bInterfaceClass != LIBUSB_CLASS_VENDOR_SPEC) continue;
      std::uint8_t found_in = 0, found_out = 0;
      for (int e = 0; e < alt.bNumEndpoints; ++e) {
        const libusb_endpoint_descriptor& ep = alt.endpoint[e];
        if ((ep.bmAttributes & LIBUSB_TRANSFER_TYPE_MASK) != LIBUSB_TRANSFER_TYPE_BULK) continue;
        if ((ep.bEndpointAddress & LIBUSB_ENDPOINT_DIR_MASK) == LIBUSB_ENDPOINT_IN) {
          if (!found_in) found_in = ep.bEndpointAddress;
        } else if (!found_out) {
          found_out = ep.bEndpointAddress;
        }
      }
      if (found_in) {
        chosen = alt.bInterfaceNumber;
        in = found_in;
        out = found_out;
      }
    }
  libusb_free_config_descriptor(config);
  if (chosen < 0) {
    last_error_ = "USB device " + id + " has no interface with a bulk IN endpoint; is it a facecap device?";
    libusb_close(handle);
    return false;
  }
  detached_driver_ = false;
  if (options_.detach_kernel_driver && libusb_kernel_driver_active(handle, chosen) == 1) {
    rc = libusb_detach_kernel_driver(handle, chosen);
    if (rc != LIBUSB_SUCCESS) {
      last_error_ = LibusbMessage(("detaching the kernel driver of " + id).c_str(), rc);
      libusb_close(handle);
      return false;
    }
    detached_driver_ = true;
  }
  rc = libusb_claim_interface(handle, chosen);
  if (rc != LIBUSB_SUCCESS) {
    last_error_ = LibusbMessage(("claiming interface " + std::to_string(chosen) + " of " + id).c_str(), rc);
    if (detached_driver_) libusb_attach_kernel_driver(handle, chosen);
    libusb_close(handle);
    return false;
  }
  impl_->handle = handle;
  interface_ = chosen;
  in_endpoint_ = in;
  out_endpoint_ = out;
  arrived_ = false;
  last_error_.clear();
  return true;
}

TransferResult LibusbTransport::BulkRead(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) {
  TransferResult result;
  if (!impl_->handle) return {TransferResult::Status::kNoDevice, 0, "not open"};
  int transferred = 0;
  const int rc = libusb_bulk_transfer(impl_->handle, in_endpoint_, buffer.data(),
                                      static_cast<int>(std::min<std::size_t>(buffer.size(), 1 << 30)), &transferred,
                                      TimeoutMs(timeout));
  // Even on a timeout libusb may have moved part of the data; it must not be lost.
  result.bytes = transferred > 0 ? static_cast<std::size_t>(transferred) : 0;
  switch (rc) {
    case LIBUSB_SUCCESS: result.status = TransferResult::Status::kOk; break;
    case LIBUSB_ERROR_TIMEOUT: result.status = TransferResult::Status::kTimeout; break;
    case LIBUSB_ERROR_PIPE: result.status = TransferResult::Status::kStall; break;
    case LIBUSB_ERROR_NO_DEVICE: result.status = TransferResult::Status::kNoDevice; break;
    default: result.status = TransferResult::Status::kError; break;
  }
  if (rc != LIBUSB_SUCCESS) result.message = LibusbMessage("bulk IN transfer", rc);
  return result;
}

TransferResult LibusbTransport::Write(std::span<const std::uint8_t> bytes, std::chrono::milliseconds timeout) {
  if (!impl_->handle) return {TransferResult::Status::kNoDevice, 0, "not open"};
  if (!out_endpoint_) return {TransferResult::Status::kError, 0, "device has no bulk OUT endpoint"};
  int transferred = 0;
  // libusb takes a non-const buffer for both directions; an OUT transfer only reads it.
  const int rc = libusb_bulk_transfer(impl_->handle, out_endpoint_, const_cast<std::uint8_t*>(bytes.data()),
                                      static_cast<int>(bytes.size()), &transferred, TimeoutMs(timeout));
  TransferResult result;
  result.bytes = transferred > 0 ? static_cast<std::size_t>(transferred) : 0;
  result.status = rc == LIBUSB_SUCCESS           ? TransferResult::Status::kOk
                  : rc == LIBUSB_ERROR_TIMEOUT   ? TransferResult::Status::kTimeout
                  : rc == LIBUSB_ERROR_PIPE      ? TransferResult::Status::kStall
                  : rc == LIBUSB_ERROR_NO_DEVICE ? TransferResult::Status::kNoDevice
                                                 : TransferResult::Status::kError;
  if (rc != LIBUSB_SUCCESS) result.message = LibusbMessage("bulk OUT transfer", rc);
  return result;
}

bool LibusbTransport::ClearHalt() {
  if (!impl_->handle) return false;
  const int rc = libusb_clear_halt(impl_->handle, in_endpoint_);
  if (rc != LIBUSB_SUCCESS) last_error_ = LibusbMessage("libusb_clear_halt", rc);
  return rc == LIBUSB_SUCCESS;
}

void LibusbTransport::Close() {
  if (!impl_->handle) return;
  // After an unplug these fail with NO_DEVICE; that is expected and harmless.
  libusb_release_interface(impl_->handle, interface_);
  if (detached_driver_) libusb_attach_kernel_driver(impl_->handle, interface_);
  libusb_close(impl_->handle);
  impl_->handle = nullptr;
  interface_ = -1;
  detached_driver_ = false;
  in_endpoint_ = out_endpoint_ = 0;
}

bool LibusbTransport::WaitForDevice(std::chrono::milliseconds timeout) {
  if (!impl_->context || hotplug_handle_ == 0) {
    // No hot-plug notifications: the caller simply polls with its backoff.
    std::this_thread::sleep_for(timeout);
    return true;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int completed = 0;
  while (!arrived_) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    timeval tv{static_cast<time_t>(left.count() / 1'000'000), static_cast<suseconds_t>(left.count() % 1'000'000)};
    libusb_handle_events_timeout_completed(impl_->context, &tv, &completed);
  }
  return arrived_.load();
}

}  // namespace facecap::acq

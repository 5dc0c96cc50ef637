#include "acquisition/marker_source.h"

#include "acquisition/qtm/qtm_client.h"
#include "acquisition/replay/replay_source.h"
#include "acquisition/usb/libusb_transport.h"
#include "acquisition/usb/usb_source.h"
#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::acq {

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

std::unique_ptr<MarkerSource> OpenSource(const std::string& url) {
  if (io::StartsWith(url, "qtm://")) return std::make_unique<qtm::QtmClient>(qtm::QtmClientOptions::FromUrl(url));
  if (io::StartsWith(url, "replay://")) return std::make_unique<ReplaySource>(ParseReplayUrl(url));
  if (io::StartsWith(url, "usb://"))
    return std::make_unique<UsbSource>(std::make_unique<LibusbTransport>(), ParseUsbUrl(url));
  throw OptionsError("unknown source \"" + url +
                     "\": use qtm://HOST[:PORT] (Qualisys QTM RT or facecap tracker-sim), replay://FILE[?speed=X] "
                     "or usb://VID:PID");
}

}  // namespace facecap::acq

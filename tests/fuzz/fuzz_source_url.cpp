// libFuzzer target: the source URLs `facecap record`, the studio and the demo take (qtm://,
// replay://, usb://, pulse://). Each parser must accept or refuse any text with OptionsError,
// never crash or hang, and CheckSourceUrl (what `record` validates before touching the disk) must
// agree exactly with the scheme's own parser. Nothing here opens a socket, a file or a device.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "acquisition/audio/audio_source.h"
#include "acquisition/marker_source.h"
#include "acquisition/qtm/qtm_client.h"
#include "acquisition/replay/replay_source.h"
#include "acquisition/usb/usb_source.h"
#include "core/error.h"
#include "core/log.h"

namespace {

using namespace facecap;

template <typename Parse>
bool Accepts(Parse&& parse) {
  try {
    parse();
    return true;
  } catch (const OptionsError&) {
    return false;
  }
}

void Check(const std::string& url) {
  const bool checked = Accepts([&] { acq::CheckSourceUrl(url); });
  bool parsed = false;
  if (url.rfind("qtm://", 0) == 0) {
    parsed = Accepts([&] {
      const acq::qtm::QtmClientOptions options = acq::qtm::QtmClientOptions::FromUrl(url);
      options.Check();  // what FromUrl accepts, the client accepts
      if (options.host.empty() || options.port == 0) std::abort();
    });
  } else if (url.rfind("replay://", 0) == 0) {
    parsed = Accepts([&] {
      const acq::ReplaySourceOptions options = acq::ParseReplayUrl(url);
      if (options.file.empty()) std::abort();
    });
  } else if (url.rfind("usb://", 0) == 0) {
    parsed = Accepts([&] { acq::ParseUsbUrl(url); });
  }
  if (checked != parsed) std::abort();
  for (const char* what : {"source", "sink"}) {
    Accepts([&] {
      const std::string name = acq::ParsePulseUrl(url, what);
      if (name.find_first_of("/?# \t\n") != std::string::npos) std::abort();
    });
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (facecap::Log().set_level(spdlog::level::off), true);
  (void)quiet;
  if (size > 4096) return 0;  // URLs are short; longer inputs only slow the search
  const std::string text(reinterpret_cast<const char*>(data), size);
  Check(text);
  // The same text after each scheme, so the fuzzer reaches every parser's host/port/query code.
  for (const char* scheme : {"qtm://", "replay://", "usb://", "pulse://"}) Check(scheme + text);
  return 0;
}

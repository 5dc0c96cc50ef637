// libFuzzer target: the emulated tracker's command interpreter, driven as a client drives it. The
// input is a session of commands, one per line (a NUL ends a command as it ends a packet's text),
// run through the real HandleCommand on a tracker that is never started (CommandProbe: one client,
// its replies read back from a socket pair). Whatever the commands: every reply is a well-formed
// packet of a known type, each command is answered with a bounded number of packets, and the
// tracker's retained state stays bounded.
#include <cstdint>
#include <memory>
#include <string_view>

#include "acquisition/qtm/tracker_internal.h"
#include "acquisition/qtm/tracker_server.h"
#include "core/error.h"
#include "core/log.h"

namespace {

using facecap::acq::qtm::EmulatedTracker;
using facecap::acq::qtm::PacketType;

facecap::core::Take MakeTake() {
  facecap::core::Take take({"LEar", "REar", "Chin"}, 20, 100.0);
  take.first_frame = 1;
  for (std::int64_t f = 0; f < take.frame_count(); ++f)
    for (int m = 0; m < 3; ++m) {
      take.Position(f, m) = Eigen::Vector3f(static_cast<float>(f), static_cast<float>(m), 1.0f);
      take.flags(f, m) = facecap::core::kMeasured;
    }
  facecap::core::AnalogChannel sync;
  sync.name = "sync";
  sync.unit = "V";
  sync.rate_hz = 200.0;
  for (int s = 0; s < 40; ++s) sync.samples.push_back(static_cast<float>(s));
  take.analog.push_back(sync);
  take.metadata["timecode"] = "10:00:01:00";
  return take;
}

EmulatedTracker& Tracker() {
  static EmulatedTracker* tracker = [] {
    facecap::Log().set_level(spdlog::level::off);  // refused commands are logged; not news here
    facecap::acq::qtm::EmulatedTrackerOptions options;
    options.port = 0;
    options.autostart = false;
    return new EmulatedTracker({MakeTake()}, options);
  }();
  return *tracker;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  EmulatedTracker& tracker = Tracker();
  EmulatedTracker::CommandProbe probe(tracker);
  int commands = 0;
  for (std::size_t pos = 0; pos <= input.size() && commands < 64; ++commands) {
    std::size_t end = input.find('\n', pos);
    if (end == std::string_view::npos) end = input.size();
    std::string_view text = input.substr(pos, end - pos);
    text = text.substr(0, text.find('\0'));
    pos = end + 1;
    bool keep = true;
    try {
      keep = probe.Run(text);
    } catch (const facecap::Error&) {
      __builtin_trap();  // HandleCommand answers bad commands; it never throws at the client
    }
    const auto replies = probe.TakeReplies();
    if (replies.size() > 4) __builtin_trap();  // a command gets a reply, an event, a file: never a flood
    for (const auto& packet : replies)
      if (static_cast<std::uint32_t>(packet.type) > static_cast<std::uint32_t>(PacketType::kQtmFile)) __builtin_trap();
    if (!keep) break;
  }
  if (tracker.ControlCommands().size() > EmulatedTracker::kControlHistory) __builtin_trap();
  return 0;
}

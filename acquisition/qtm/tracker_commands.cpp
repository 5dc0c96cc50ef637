// The emulated tracker's command interpreter: every command of FACTS.md §1 with QTM's replies.
#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "acquisition/qtm/parameters_xml.h"
#include "acquisition/qtm/tracker_internal.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/log.h"

namespace facecap::acq::qtm {
namespace {

// Strictly a whole number >= 1 (rates, divisors, ports).
bool ParsePositive(const std::string& text, long& value) {
  char* end = nullptr;
  value = std::strtol(text.c_str(), &end, 10);
  return !text.empty() && *end == '\0' && value >= 1;
}

// Every n-th frame; more than this would never send a frame of any take.
constexpr long kMaxDivisor = 1000000;

}  // namespace

TrackerCommand ParseTrackerCommand(std::string_view text) {
  TrackerCommand command;
  // Split by hand (no stream locale, no copies per word beyond the word itself).
  std::size_t pos = 0, rest_at = std::string_view::npos;
  const auto space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (pos < text.size()) {
    while (pos < text.size() && space(text[pos])) ++pos;
    if (pos >= text.size()) break;
    const std::size_t begin = pos;
    while (pos < text.size() && !space(text[pos])) ++pos;
    if (command.words.size() == 1) rest_at = begin;
    command.words.emplace_back(text.substr(begin, pos - begin));
  }
  if (!command.words.empty()) command.verb = Lower(command.words[0]);
  if (rest_at != std::string_view::npos) command.rest = std::string(text.substr(rest_at));
  return command;
}

bool ParseStreamFrames(const std::vector<std::string>& words, double rate_hz, StreamRequest& request) {
  std::size_t i = 1;
  if (i >= words.size()) return false;
  const std::string rate = Lower(words[i]);
  if (rate == "stop") {
    request.stop = true;
    return words.size() == 2;
  }
  long n = 0;
  if (rate == "allframes") {
    request.divisor = 1;
  } else if (rate.rfind("frequency:", 0) == 0 || rate.rfind("frequencydivisor:", 0) == 0) {
    const bool is_divisor = rate[9] != ':';
    std::string number = rate.substr(rate.find(':') + 1);
    // The C++ SDK writes "FrequencyDivisor: n" with a space, so the number may be the next word.
    if (number.empty() && i + 1 < words.size()) number = words[++i];
    if (!ParsePositive(number, n)) return false;
    // Bounded before the cast: a divisor that wraps to 0 would divide by zero on the clock thread.
    if (is_divisor && n > kMaxDivisor) return false;
    const double divisor = is_divisor ? static_cast<double>(n) : std::round(rate_hz / static_cast<double>(n));
    request.divisor = static_cast<int>(std::clamp(divisor, 1.0, static_cast<double>(kMaxDivisor)));
  } else {
    return false;
  }
  ++i;
  if (i < words.size() && Lower(words[i]).rfind("udp", 0) == 0) {
    // UDP:port or UDP:addr:port (the address defaults to the client's, as QTM does)
    const std::string& spec = words[i];
    const std::size_t last = spec.rfind(':');
    if (spec.size() < 4 || spec[3] != ':' || !ParsePositive(spec.substr(last + 1), n) || n > 65535) return false;
    request.udp = true;
    request.udp_port = static_cast<std::uint16_t>(n);
    if (last > 3) request.udp_host = spec.substr(4, last - 4);
    ++i;
  }
  std::string list;
  for (; i < words.size(); ++i) list += words[i] + " ";
  try {
    request.components = ParseComponentRequests(list);
  } catch (const ProtocolError&) {
    return false;
  }
  request.key = Lower(list);
  return true;
}

bool EmulatedTracker::HandleCommand(Client& client, std::string_view text) {
  auto reply = [&](const std::string& message) { return client.Send(EncodeCommand(message)); };
  auto error = [&](const std::string& message) { return client.Send(EncodeError(message)); };
  const TrackerCommand command = ParseTrackerCommand(text);
  const std::vector<std::string>& words = command.words;
  if (words.empty()) return error("Parse Error");
  const std::string& verb = command.verb;
  for (const char* control : {"takecontrol", "releasecontrol", "new", "start", "stop", "close", "save", "load",
                              "loadproject", "reprocess", "calibrate"})
    if (verb == control) {
      // Bounded: a client repeating commands forever must not grow the server.
      std::lock_guard lock(mutex_);
      if (control_commands_.size() >= kControlHistory) control_commands_.pop_front();
      control_commands_.push_back(verb);
      ++control_command_count_;
    }
  const std::string& rest = command.rest;
  auto is_master = [&] {
    std::lock_guard lock(mutex_);
    return master_.get() == &client;
  };
  auto need_master = [&] {
    if (is_master()) return true;
    error("You must be master to issue this command");
    return false;
  };

  if (verb == "version") {
    if (words.size() == 1) return reply("Version is 1." + std::to_string(client.version_minor));
    int major = 0, minor = 0;
    char tail = 0;
    if (words.size() != 2 || std::sscanf(words[1].c_str(), "%d.%d%c", &major, &minor, &tail) != 2)
      return error("Parse Error");
    // QTM's refusal, and which versions this emulator does serve (older ones change the packet
    // layouts; docs/qtm-emulator.md).
    if (major != 1 || minor < kMinVersionMinor || minor > kMaxVersionMinor)
      return error("Version NOT supported (this emulator serves 1." + std::to_string(kMinVersionMinor) + " to 1." +
                   std::to_string(kMaxVersionMinor) + ")");
    client.version_minor = minor;
    return reply("Version set to 1." + std::to_string(minor));
  }
  if (verb == "qtmversion") return reply("QTM Version is 2.x (facecap emulator)");
  if (verb == "byteorder") return reply("Byte order is little endian");
  // No licence is enforced by an emulator: every code passes, as a licensed QTM answers.
  if (verb == "checklicense") return words.size() < 2 ? error("Parse Error") : reply("License pass");
  if (verb == "getstate") {
    EventId state = EventId::kConnected;
    {
      std::lock_guard lock(mutex_);
      state = state_;
    }
    return client.Send(EncodeEvent(state));
  }
  if (verb == "getparameters") {
    ParameterSections sections;
    try {
      sections = ParameterSections::Parse(rest);
    } catch (const ProtocolError&) {
      return error("Parse Error");
    }
    if (sections.calibration && !sections.general && !sections.the_3d && !sections.analog)
      return client.Send(EncodeString(PacketType::kXml, MakeCalibrationXml(client.version_minor, options_.cameras, false)));
    ParametersXmlOptions xml;
    xml.version_minor = client.version_minor;
    xml.cameras = options_.cameras;
    StreamDescription description;
    {
      std::lock_guard lock(mutex_);
      const core::Take& take = takes_[current_take_];
      xml.capture_time_s = take.duration_s();
      const auto fps = take.metadata.find("timecode_fps");
      xml.timecode_fps = fps == take.metadata.end() ? 30 : std::max(1, std::atoi(fps->second.c_str()));
      description = description_;
    }
    return client.Send(EncodeString(PacketType::kXml, MakeParametersXml(description, sections, xml)));
  }
  if (verb == "getcurrentframe") {
    std::vector<ComponentRequest> components;
    try {
      components = ParseComponentRequests(rest);
    } catch (const ProtocolError&) {
      return error("Parse Error");
    }
    std::optional<ServedFrame> frame;
    {
      std::lock_guard lock(mutex_);
      frame = last_frame_;
    }
    if (!frame) return client.Send(EncodePacket(PacketType::kNoMoreData, {}));
    return client.Send(EncodeDataPacket(frame->frame, components, &frame->analog_latest));
  }
  if (verb == "streamframes") {
    StreamRequest request;
    double rate_hz = 0;
    {
      std::lock_guard lock(mutex_);
      rate_hz = description_.rate_hz;
    }
    if (!ParseStreamFrames(words, rate_hz, request)) return error("Parse Error");
    sockaddr_in target = client.peer_addr;
    if (request.udp) {
      if (!request.udp_host.empty() && ::inet_pton(AF_INET, request.udp_host.c_str(), &target.sin_addr) != 1)
        return error("Parse Error");
      // The stream goes back to whoever asked, unless the operator allowed redirects: otherwise any
      // client could aim a flood of datagrams at a third host.
      if (!options_.udp_redirect && target.sin_addr.s_addr != client.peer_addr.sin_addr.s_addr) {
        char own[INET_ADDRSTRLEN] = {};
        ::inet_ntop(AF_INET, &client.peer_addr.sin_addr, own, sizeof(own));
        return error("UDP streams go only to the client's own address (" + std::string(own) +
                     "); the tracker was not started with UDP redirects allowed");
      }
      target.sin_port = htons(request.udp_port);
    }
    std::lock_guard lock(mutex_);
    client.streaming = !request.stop;
    if (!request.stop) {
      client.components = std::move(request.components);
      client.components_key = std::move(request.key);
      client.divisor = request.divisor;
      client.udp = request.udp;
      client.udp_target = target;
    }
    return true;  // QTM sends no reply to StreamFrames
  }
  if (verb == "takecontrol") {
    // QTM asks for the password only when one is configured; then it must match exactly.
    if (!options_.password.empty() && (words.size() != 2 || words[1] != options_.password))
      return error("Wrong or missing password");
    {
      std::lock_guard lock(mutex_);
      if (master_.get() == &client) return reply("You are already master");
    }
    {
      std::lock_guard lock(mutex_);
      if (master_ && master_.get() != &client) {
        // Fall through to the error below, outside the lock (sending may block).
      } else {
        for (const auto& c : clients_)
          if (c.get() == &client) master_ = c;
      }
    }
    if (!is_master()) {
      std::string holder;
      {
        std::lock_guard lock(mutex_);
        if (master_) holder = master_->peer;
      }
      // QTM names the master ("127.0.0.1 (1832) is already master"); the studio shows this text.
      return error("Another client is already master (" + holder + ")");
    }
    return reply("You are now master");
  }
  if (verb == "releasecontrol") {
    {
      std::lock_guard lock(mutex_);
      if (master_.get() != &client) return reply("You are already a regular client");
      master_.reset();
    }
    return reply("You are now a regular client");
  }
  if (verb == "new") {
    if (!need_master()) return true;
    if (capturing()) return error("Measurement is already running");
    // A new measurement connects to the (emulated) cameras: every client hears Connected.
    const bool ok = reply("Creating new connection");
    {
      std::lock_guard lock(mutex_);
      state_ = EventId::kConnected;
    }
    Broadcast(EncodeEvent(EventId::kConnected));
    return ok;
  }
  if (verb == "start") {
    if (!need_master()) return true;
    const bool from_file = words.size() > 1 && Lower(words[1]) == "rtfromfile";
    if (capturing()) return error(from_file ? "RT from file already running" : "Measurement is already running");
    // The reply goes out before the clock thread can send CaptureStarted, as QTM orders them.
    const bool ok = reply(from_file ? "Starting RT from file" : "Starting measurement");
    {
      std::lock_guard lock(mutex_);
      from_file_requested_ = from_file;
    }
    StartCapture();
    return ok;
  }
  if (verb == "stop") {
    if (!need_master()) return true;
    const bool ok = reply("Stopping measurement");
    StopCapture();
    return ok;
  }
  if (verb == "close") {
    if (!need_master()) return true;
    const bool ok = reply("Closing connection");
    bool running = false;
    {
      // A running capture stops first; ConnectionClosed then follows its stop event.
      std::lock_guard lock(mutex_);
      running = capturing_;
      if (running) {
        close_after_stop_ = true;
        stop_requested_ = true;
      } else {
        state_ = EventId::kConnectionClosed;
      }
    }
    if (running) cv_.notify_all();
    else Broadcast(EncodeEvent(EventId::kConnectionClosed));
    return ok;
  }
  if (verb == "save") {
    if (!need_master()) return true;
    if (words.size() < 2) return error("Parse Error");
    const bool ok = reply("Measurement saved");
    Broadcast(EncodeEvent(EventId::kCaptureSaved));
    return ok;
  }
  if (verb == "trig") {
    const bool ok = reply("Trig ok");
    Broadcast(EncodeEvent(EventId::kTrigger));
    return ok;
  }
  if (verb == "setqtmevent") {
    if (words.size() < 2) return error("Parse Error");
    return reply("Event set");
  }
  if (verb == "getcapturec3d") {
    std::string packet;
    try {
      std::size_t take = 0;
      {
        std::lock_guard lock(mutex_);
        take = current_take_;
      }
      packet = EncodePacket(PacketType::kC3dFile, io::SerializeC3d(takes_[take]));
    } catch (const Error& e) {
      Log().warn("emulated tracker: GetCaptureC3D failed: {}", e.what());
      return error("Capture could not be sent: " + std::string(e.what()));
    }
    return reply("Sending capture") && client.Send(packet);
  }
  // What the emulator cannot do, refused in QTM's own words (docs/qtm-emulator.md says why).
  if (verb == "getcaptureqtm") return error("Error sending QTM file");  // it has C3D takes, no .qtm files
  if (verb == "load") {
    if (!need_master()) return true;
    if (words.size() < 2) return error("Missing file name");
    return error("Failed to load measurement");  // it serves only the takes it was started with
  }
  if (verb == "loadproject") {
    if (!need_master()) return true;
    if (words.size() < 2) return error("Missing project name");
    return error("Failed to load project");  // it has no QTM projects
  }
  if (verb == "reprocess") {
    if (!need_master()) return true;
    if (capturing()) return error("RT from file running");
    return error("No file open");  // the takes are already processed data (no 2D to reprocess)
  }
  if (verb == "calibrate") {
    if (!need_master()) return true;
    const bool refine = words.size() > 1 && Lower(words[1]) == "refine";
    if (words.size() > 2 || (words.size() == 2 && !refine)) return error("Parse Error");
    if (capturing()) return error("Measurement is already running");
    // The emulated cameras keep their fixed calibration: the result comes at once, framed by the
    // calibration events, as QTM sends it when a calibration finishes.
    const bool ok = reply("Starting calibration");
    Broadcast(EncodeEvent(EventId::kCalibrationStarted));
    client.Send(EncodeString(PacketType::kXml, MakeCalibrationXml(client.version_minor, options_.cameras, refine)));
    Broadcast(EncodeEvent(EventId::kCalibrationStopped));
    return ok;
  }
  return error("Parse Error");
}

bool EmulatedTracker::HandleSettings(Client& client, std::string_view xml) {
  // QTM's two answers; what was wrong goes to the log (QTM's wording has no room for it).
  auto failed = [&](const std::string& why) {
    Log().info("emulated tracker: settings from {} refused: {}", client.peer, why);
    return client.Send(EncodeError("Setting parameters failed"));
  };
  {
    std::lock_guard lock(mutex_);
    if (master_.get() != &client) return client.Send(EncodeError("You must be master to issue this command"));
  }
  SettingsRequest request;
  try {
    request = ParseSettingsXml(xml);
  } catch (const ProtocolError& e) {
    return failed(e.what());
  }
  if (!request.unsupported.empty()) {
    std::string list;
    for (const std::string& item : request.unsupported) list += (list.empty() ? "" : ", ") + item;
    return failed("the emulator cannot honour " + list);
  }
  std::string why;  // the refusal, decided under the lock and sent without it
  {
    std::lock_guard lock(mutex_);
    if (capturing_) {
      why = "a capture is running; change settings between captures";
    } else if (request.frequency_hz &&
               !(*request.frequency_hz >= kMinStreamRateHz && *request.frequency_hz <= kMaxStreamRateHz)) {
      // What a client can record (marker_source.h's limits).
      why = "General/Frequency must be in [" + io::FormatDouble(kMinStreamRateHz) + ", " +
            io::FormatDouble(kMaxStreamRateHz) + "] Hz";
    } else if (!request.labels.empty()) {
      std::vector<std::string> sorted = request.labels;
      std::sort(sorted.begin(), sorted.end());
      if (description_.unlabelled)
        why = "an unlabelled stream has no labels to rename";
      else if (request.labels.size() != description_.marker_names.size())
        why = "The_3D has " + std::to_string(request.labels.size()) + " labels; the takes have " +
              std::to_string(description_.marker_names.size()) + " markers";
      else if (sorted.front().empty() || std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
        why = "labels must be non-empty and distinct";
    }
    if (why.empty()) {
      // Honoured: the next capture samples the takes at the new rate; the labels rename the markers.
      if (request.frequency_hz) description_.rate_hz = *request.frequency_hz;
      if (!request.labels.empty()) description_.marker_names = request.labels;
    }
  }
  if (!why.empty()) return failed(why);
  const bool ok = client.Send(EncodeCommand("Setting parameters succeeded"));
  Broadcast(EncodeEvent(EventId::kCameraSettingsChanged));
  return ok;
}

}  // namespace facecap::acq::qtm

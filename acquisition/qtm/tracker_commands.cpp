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
#include "core/log.h"

namespace facecap::acq::qtm {
namespace {

std::string Lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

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
    request.components = ParseComponentList(list);
  } catch (const ProtocolError&) {
    return false;
  }
  for (const ComponentType type : request.components) request.key += std::to_string(static_cast<int>(type)) + ",";
  return true;
}

bool EmulatedTracker::HandleCommand(Client& client, std::string_view text) {
  auto reply = [&](const std::string& message) { return client.Send(EncodeCommand(message)); };
  auto error = [&](const std::string& message) { return client.Send(EncodeError(message)); };
  const TrackerCommand command = ParseTrackerCommand(text);
  const std::vector<std::string>& words = command.words;
  if (words.empty()) return error("Parse Error");
  const std::string& verb = command.verb;
  for (const char* control : {"takecontrol", "releasecontrol", "new", "start", "stop", "close", "save"})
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
    error("Command requires master mode (send TakeControl)");
    return false;
  };

  if (verb == "version") {
    if (words.size() == 1) return reply("Version is 1." + std::to_string(client.version_minor));
    int major = 0, minor = 0;
    char tail = 0;
    if (words.size() != 2 || std::sscanf(words[1].c_str(), "%d.%d%c", &major, &minor, &tail) != 2)
      return error("Parse Error");
    if (major != 1 || minor < kMinVersionMinor || minor > kMaxVersionMinor) return error("Version NOT supported");
    client.version_minor = minor;
    return reply("Version set to 1." + std::to_string(minor));
  }
  if (verb == "qtmversion") return reply("QTM Version is 2.x (facecap emulator)");
  if (verb == "byteorder") return reply("Byte order is little endian");
  if (verb == "getstate") {
    EventId state = EventId::kConnected;
    {
      std::lock_guard lock(mutex_);
      if (capturing_) state = EventId::kCaptureStarted;
      else if (any_capture_) state = EventId::kCaptureStopped;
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
    ParametersXmlOptions xml;
    xml.version_minor = client.version_minor;
    xml.cameras = options_.cameras;
    {
      std::lock_guard lock(mutex_);
      xml.capture_time_s = takes_[current_take_].duration_s();
    }
    return client.Send(EncodeString(PacketType::kXml, MakeParametersXml(description_, sections, xml)));
  }
  if (verb == "getcurrentframe") {
    std::vector<ComponentType> components;
    try {
      components = ParseComponentList(rest);
    } catch (const ProtocolError&) {
      return error("Parse Error");
    }
    std::optional<Frame> frame;
    {
      std::lock_guard lock(mutex_);
      frame = last_frame_;
    }
    if (!frame) return client.Send(EncodePacket(PacketType::kNoMoreData, {}));
    return client.Send(EncodeDataPacket(*frame, components));
  }
  if (verb == "streamframes") {
    StreamRequest request;
    if (!ParseStreamFrames(words, description_.rate_hz, request)) return error("Parse Error");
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
    {
      std::lock_guard lock(mutex_);
      if (master_ && master_.get() != &client) {
        // Fall through to the error below, outside the lock (sending may block).
      } else {
        for (const auto& c : clients_)
          if (c.get() == &client) master_ = c;
      }
    }
    if (!is_master()) return error("Another client is already master");
    return reply("You are now master");
  }
  if (verb == "releasecontrol") {
    {
      std::lock_guard lock(mutex_);
      if (master_.get() == &client) master_.reset();
    }
    return reply("You are now a regular client");
  }
  if (verb == "new") {
    if (!need_master()) return true;
    if (capturing()) return error("Measurement is already running");
    return reply("Creating new connection");
  }
  if (verb == "start") {
    if (!need_master()) return true;
    const bool from_file = words.size() > 1 && Lower(words[1]) == "rtfromfile";
    if (capturing()) return error("Measurement is already running");
    // The reply goes out before the clock thread can send CaptureStarted, as QTM orders them.
    const bool ok = reply(from_file ? "Starting RT from file" : "Starting measurement");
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
    StopCapture();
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
  return error("Parse Error");
}

}  // namespace facecap::acq::qtm

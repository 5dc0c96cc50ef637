// The emulated tracker's command interpreter: every command of FACTS.md §1 with QTM's replies.
#include <arpa/inet.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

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

// The parts of a StreamFrames command after the verb. Returns false for a parse error.
struct StreamRequest {
  bool stop = false;
  int divisor = 1;
  bool udp = false;
  std::string udp_host;
  std::uint16_t udp_port = 0;
  std::vector<ComponentType> components;
  std::string key;
};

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
    request.divisor = is_divisor ? static_cast<int>(n) : std::max(1, static_cast<int>(std::lround(rate_hz / static_cast<double>(n))));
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

}  // namespace

bool EmulatedTracker::HandleCommand(Client& client, std::string_view text) {
  const int timeout = options_.send_timeout_ms;
  auto reply = [&](const std::string& message) { return client.Send(EncodeCommand(message), timeout); };
  auto error = [&](const std::string& message) { return client.Send(EncodeError(message), timeout); };
  std::vector<std::string> words;
  {
    std::istringstream in{std::string(text)};
    for (std::string word; in >> word;) words.push_back(word);
  }
  if (words.empty()) return error("Parse Error");
  const std::string verb = Lower(words[0]);
  for (const char* control : {"takecontrol", "releasecontrol", "new", "start", "stop", "close", "save"})
    if (verb == control) {
      std::lock_guard lock(mutex_);
      control_commands_.push_back(verb);
    }
  const std::string rest = words.size() > 1 ? std::string(text.substr(text.find(words[1]))) : std::string();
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
    return client.Send(EncodeEvent(state), timeout);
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
    return client.Send(EncodeString(PacketType::kXml, MakeParametersXml(description_, sections, xml)), timeout);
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
    if (!frame) return client.Send(EncodePacket(PacketType::kNoMoreData, {}), timeout);
    return client.Send(EncodeDataPacket(*frame, components), timeout);
  }
  if (verb == "streamframes") {
    StreamRequest request;
    if (!ParseStreamFrames(words, description_.rate_hz, request)) return error("Parse Error");
    sockaddr_in target = client.peer_addr;
    if (request.udp) {
      if (!request.udp_host.empty() && ::inet_pton(AF_INET, request.udp_host.c_str(), &target.sin_addr) != 1)
        return error("Parse Error");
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
    return reply("Sending capture") && client.Send(packet, std::max(timeout, 10000));
  }
  return error("Parse Error");
}

}  // namespace facecap::acq::qtm

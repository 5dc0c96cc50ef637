#include "acquisition/qtm/qtm_client.h"

#include <netdb.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <utility>

#include "acquisition/qtm/parameters_xml.h"
#include "core/error.h"
#include "core/log.h"
#include "core/options.h"

namespace facecap::acq::qtm {
namespace {

using Clock = std::chrono::steady_clock;

// A connection failure that is not the peer's fault in the protocol sense (refused, closed,
// timed out). Caught in the I/O thread only.
class ConnectionLost : public Error {
 public:
  using Error::Error;
};
class Stopping : public Error {
 public:
  Stopping() : Error("stopping") {}
};
// Parameters that are malformed or describe a stream facecap cannot record (DescriptionProblem):
// the connection closes and SourceStatus::refused says why.
class ParametersRefused : public ProtocolError {
 public:
  using ProtocolError::ProtocolError;
};

std::int64_t MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

UniqueFd ConnectTo(const std::string& host, std::uint16_t port, std::chrono::milliseconds timeout) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (rc != 0) throw ConnectionLost("cannot resolve " + host + ": " + ::gai_strerror(rc));
  std::unique_ptr<addrinfo, decltype(&::freeaddrinfo)> list(found, &::freeaddrinfo);
  std::string why = "no address";
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    UniqueFd fd(::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol));
    if (!fd.valid()) continue;
    if (::connect(fd.get(), a->ai_addr, a->ai_addrlen) != 0 && errno != EINPROGRESS) {
      why = std::strerror(errno);
      continue;
    }
    pollfd p{fd.get(), POLLOUT, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count())) != 1) {
      why = "timed out after " + std::to_string(timeout.count()) + " ms";
      continue;
    }
    int error = 0;
    socklen_t len = sizeof(error);
    ::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &error, &len);
    if (error != 0) {
      why = std::strerror(error);
      continue;
    }
    ConfigureStreamSocket(fd.get());
    return fd;
  }
  throw ConnectionLost("cannot connect to " + host + ":" + std::to_string(port) + ": " + why);
}

}  // namespace

void QtmClientOptions::Check() const {
  const char* owner = "QtmClientOptions";
  CheckOption(!host.empty(), owner, "host", host, "must not be empty");
  CheckOption(port != 0, owner, "port", port, "must be > 0");
  CheckOption(connect_timeout.count() > 0, owner, "connect_timeout", connect_timeout.count(), "must be > 0 ms");
  CheckOption(command_timeout.count() > 0, owner, "command_timeout", command_timeout.count(), "must be > 0 ms");
  CheckOption(stall_timeout.count() > 0, owner, "stall_timeout", stall_timeout.count(), "must be > 0 ms");
  CheckOption(queue_capacity >= 1, owner, "queue_capacity", queue_capacity, "must be >= 1");
  CheckOption(initial_backoff.count() > 0, owner, "initial_backoff", initial_backoff.count(), "must be > 0 ms");
  CheckOption(max_backoff >= initial_backoff, owner, "max_backoff", max_backoff.count(), "must be >= initial_backoff");
  CheckOption(max_version_minor <= kMaxVersionMinor && max_version_minor >= min_version_minor, owner,
              "max_version_minor", max_version_minor, "must be in [min_version_minor, 28]");
  CheckOption(udp_max_datagram_bytes >= kHeaderBytes + 16 && udp_max_datagram_bytes <= 65535, owner,
              "udp_max_datagram_bytes", udp_max_datagram_bytes, "must be in [24, 65535]");
  CheckOption(min_version_minor >= 1, owner, "min_version_minor", min_version_minor, "must be >= 1");
}

QtmClientOptions QtmClientOptions::FromUrl(const std::string& url) {
  const std::string scheme = "qtm://";
  if (url.rfind(scheme, 0) != 0) throw OptionsError("'" + url + "' is not a qtm:// URL (qtm://host[:port])");
  std::string rest = url.substr(scheme.size());
  std::string query;
  if (const std::size_t q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest.resize(q);
  }
  QtmClientOptions options;
  // "[v6 address]:port" keeps its colons inside the brackets.
  const std::size_t bracket = rest.rfind(']');
  if (const std::size_t colon = rest.rfind(':');
      colon != std::string::npos && (rest.front() != '[' || (bracket != std::string::npos && colon > bracket))) {
    const std::string port = rest.substr(colon + 1);
    int value = 0;
    const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
    if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value < 1 || value > 65535)
      throw OptionsError("'" + url + "': port '" + port + "' must be 1..65535");
    options.port = static_cast<std::uint16_t>(value);
    rest.resize(colon);
  }
  if (rest.size() >= 2 && rest.front() == '[' && rest.back() == ']') {
    rest = rest.substr(1, rest.size() - 2);
    if (rest.empty() || rest.find_first_not_of("0123456789abcdefABCDEF:.%") != std::string::npos)
      throw OptionsError("'" + url + "': [" + rest + "] is not an IPv6 address");
  } else if (rest.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-_") !=
             std::string::npos) {
    throw OptionsError("'" + url + "': host '" + rest +
                       "' may hold only letters, digits, '.', '-' and '_' (or an IPv6 address in brackets)");
  }
  if (rest.empty()) throw OptionsError("'" + url + "' names no host (qtm://host[:port])");
  options.host = rest;
  std::size_t pos = 0;
  while (pos < query.size()) {
    std::size_t amp = query.find('&', pos);
    if (amp == std::string::npos) amp = query.size();
    const std::string item = query.substr(pos, amp - pos);
    pos = amp + 1;
    const std::size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    const bool on = eq == std::string::npos || (item.substr(eq + 1) != "0" && item.substr(eq + 1) != "false");
    if (key == "unlabelled") options.unlabelled = on;
    else if (key == "analog") options.analog = on;
    else if (key == "timecode") options.timecode = on;
    else if (key == "udp") options.udp = on;  // Data packets over UDP, commands over TCP
    else throw OptionsError("'" + url + "': unknown option '" + key + "' (known: unlabelled, analog, timecode, udp)");
  }
  options.Check();
  return options;
}

QtmClient::QtmClient(QtmClientOptions options)
    : options_((options.Check(), std::move(options))),
      channel_(options_.queue_capacity, SourceChannel::WhenFull::kDropOldest) {}

QtmClient::~QtmClient() { Stop(); }

void QtmClient::Start() {
  if (thread_.joinable()) return;
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw IoError(std::string("eventfd: ") + std::strerror(errno));
  stop_ = false;
  channel_.Open();
  SetState(SourceState::kConnecting, "connecting to " + options_.host + ":" + std::to_string(options_.port));
  thread_ = std::thread([this] { Run(); });
}

void QtmClient::Stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
  channel_.Close();  // ends the backoff sleep, and every consumer's NextFrame wait
  thread_.join();
  UniqueFd(wake_fd_).Reset();
  wake_fd_ = -1;
  SetState(SourceState::kFinished, "stopped");
}

std::optional<Frame> QtmClient::NextFrame(std::chrono::milliseconds timeout) { return channel_.NextFrame(timeout); }

std::vector<SourceEvent> QtmClient::TakeEvents() { return channel_.TakeEvents(); }

SourceStatus QtmClient::status() const { return channel_.status(); }

StreamDescription QtmClient::description() const {
  std::lock_guard lock(mutex_);
  return description_;
}

QtmClient::Stats QtmClient::stats() const {
  Stats stats;
  {
    std::lock_guard lock(mutex_);
    stats = stats_;
  }
  stats.queue_drops = channel_.queue_drops();
  return stats;
}

bool QtmClient::StartCapture() {
  return RunCommands({"TakeControl", "New", "Start"},
                     {"You are now master", "Creating new connection", "Starting measurement"});
}

bool QtmClient::StopCapture() {
  return RunCommands({"TakeControl", "Stop"}, {"You are now master", "Stopping measurement"});
}

bool QtmClient::RunCommands(std::vector<std::string> texts, std::vector<std::string> expected) {
  auto command = std::make_shared<Command>();
  command->texts = std::move(texts);
  command->expected = std::move(expected);
  std::future<bool> done = command->done.get_future();
  {
    std::lock_guard lock(mutex_);
    last_command_error_.clear();
    if (!connected_ || std::this_thread::get_id() == thread_.get_id()) {
      last_command_error_ = connected_ ? "called from the I/O thread" : "not connected to the tracker";
      return false;
    }
    commands_.push_back(command);
  }
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
  const auto wait = options_.command_timeout * static_cast<int>(command->texts.size()) + std::chrono::milliseconds(500);
  if (done.wait_for(wait) != std::future_status::ready) {
    std::lock_guard lock(mutex_);
    last_command_error_ = "no reply within " + std::to_string(wait.count()) + " ms";
    return false;
  }
  const bool ok = done.get();
  std::lock_guard lock(mutex_);
  if (!ok && last_command_error_.empty()) last_command_error_ = "the connection closed before the reply";
  return ok;
}

std::string QtmClient::last_command_error() const {
  std::lock_guard lock(mutex_);
  return last_command_error_;
}

void QtmClient::SetState(SourceState state, const std::string& message) { channel_.SetState(state, message); }

void QtmClient::PushEvent(SourceEvent::Kind kind, const std::string& text) {
  channel_.PushEvent(kind, text, MonotonicNs());
}

bool QtmClient::HandleFrame(Frame frame, bool datagram) {
  frame.received_ns = MonotonicNs();
  // A frame unlike what the parameters announced (a device's channel count, the label count)
  // would make the take's storage follow the tracker's word rather than what it delivered.
  if (std::string why = shape_ ? shape_->Problem(frame) : std::string(); !why.empty()) {
    std::uint64_t count = 0;
    {
      std::lock_guard lock(mutex_);
      count = ++stats_.shape_mismatches;
    }
    // Rate-limited: the 1st, 2nd, 4th, 8th … misshapen frame is logged and reported.
    if (std::has_single_bit(count)) {
      const std::string text = "dropped a frame unlike the announced stream (" + std::to_string(count) +
                               " so far): " + why;
      Log().warn("QTM client {}:{}: {}", options_.host, options_.port, text);
      PushEvent(SourceEvent::Kind::kOther, text);
    }
    return false;
  }
  std::unique_lock lock(mutex_);
  if (datagram && last_frame_number_ && frame.frame_number <= *last_frame_number_ &&
      *last_frame_number_ - frame.frame_number < kUdpReorderWindow) {
    ++stats_.udp_late;  // reordered or duplicated on the way: keep the frames in order
    return false;
  }
  std::uint64_t gap = 0;
  if (last_frame_number_ && frame.frame_number > *last_frame_number_ + 1) {
    gap = frame.frame_number - *last_frame_number_ - 1;
    stats_.frame_gaps += gap;
  }
  last_frame_number_ = frame.frame_number;
  const std::int64_t offset = frame.received_ns - frame.timestamp_us * 1000;
  if (!have_offset_ || offset < min_offset_ns_) {
    min_offset_ns_ = offset;
    have_offset_ = true;
  }
  const double latency_ms = static_cast<double>(offset - min_offset_ns_) / 1e6;
  // The tracker's clock when it stamps its frames, else the receive clock. A clock that does not
  // advance (a new capture, or a tracker repeating one stamp) starts the count again, so the
  // window never holds more than a second of frames.
  const std::int64_t clock_ns = frame.timestamp_us > 0 ? frame.timestamp_us * 1000 : frame.received_ns;
  if (!recent_ns_.empty() && clock_ns <= recent_ns_.back()) recent_ns_.clear();
  recent_ns_.push_back(clock_ns);
  while (recent_ns_.front() <= clock_ns - 1'000'000'000) recent_ns_.pop_front();
  const auto rate_hz = static_cast<double>(recent_ns_.size());
  lock.unlock();
  // Never blocks the socket reader on a slow consumer: a full queue drops its oldest, counted.
  channel_.Push(std::move(frame), [&](SourceStatus& status) {
    status.frames_dropped += gap;
    status.latency_ms = latency_ms;
    status.rate_hz = rate_hz;
    ++status.frames_received;
    if (status.state == SourceState::kStalled) {
      status.state = SourceState::kStreaming;
      status.message = "frames again";
      ++status.status_sequence;
    }
  });
  return true;
}

void QtmClient::Run() {
  auto backoff = options_.initial_backoff;
  while (!stop_) {
    bool streamed = false;
    std::string why;
    try {
      streamed = Session();
    } catch (const Stopping&) {
    } catch (const ParametersRefused& e) {
      why = e.detail();
      Log().error("QTM client {}:{}: malformed or unrecordable parameters, closing the connection: {}", options_.host,
                  options_.port, why);
      {
        std::lock_guard lock(mutex_);
        ++stats_.protocol_errors;
      }
      channel_.UpdateStatus([&](SourceStatus& status) { status.refused = why; });
    } catch (const ProtocolError& e) {
      why = e.what();
      Log().error("QTM client {}:{}: malformed data, closing the connection: {}", options_.host, options_.port, why);
      std::lock_guard lock(mutex_);
      ++stats_.protocol_errors;
    } catch (const std::exception& e) {
      why = e.what();
      Log().warn("QTM client {}:{}: {}", options_.host, options_.port, why);
    }
    std::deque<std::shared_ptr<Command>> orphaned;
    if (!why.empty()) channel_.UpdateStatus([&](SourceStatus& status) { status.last_error = why; });
    {
      std::lock_guard lock(mutex_);
      streamed = streamed || connected_;
      connected_ = false;
      orphaned.swap(commands_);
      stats_.udp_port = 0;
    }
    for (const auto& command : orphaned) command->done.set_value(false);
    if (stop_) break;
    if (streamed) {
      PushEvent(SourceEvent::Kind::kConnectionLost, why);
      backoff = options_.initial_backoff;
    }
    SetState(SourceState::kDisconnected, why.empty() ? "connection closed" : why);
    if (!options_.reconnect) break;
    channel_.SleepUntil(Clock::now() + backoff);  // Stop() ends it at once
    backoff = std::min(backoff * 2, options_.max_backoff);
    if (!stop_) SetState(SourceState::kConnecting, "reconnecting to " + options_.host + ":" + std::to_string(options_.port));
  }
}

bool QtmClient::Session() {
  UniqueFd fd = ConnectTo(options_.host, options_.port, options_.connect_timeout);
  UniqueFd udp;  // options_.udp: the Data packets' socket
  std::vector<char> datagram;
  if (options_.udp) {
    udp = OpenUdpReceiver(fd.get());
    datagram.resize(options_.udp_max_datagram_bytes);
  }
  PacketReader reader;
  char buffer[65536];
  auto last_data = Clock::now();
  bool handshake = true;

  auto dispatch = [&](const Packet& packet) {
    if (packet.type == PacketType::kEvent) {
      const auto id = static_cast<EventId>(DecodeEvent(packet));
      if (handshake) {
        // The GetState answer is a state, not news: a capture that was already running when we
        // (re)connected keeps its numbering, so frames missed while away count as gaps.
        std::lock_guard lock(mutex_);
        capturing_ = id == EventId::kCaptureStarted || id == EventId::kRtFromFileStarted;
        return;
      }
      if (id == EventId::kCaptureStarted || id == EventId::kRtFromFileStarted) {
        std::lock_guard lock(mutex_);
        capturing_ = true;
        last_frame_number_.reset();  // numbering restarts with every capture
        have_offset_ = false;
        last_data = Clock::now();
      } else if (id == EventId::kCaptureStopped || id == EventId::kRtFromFileStopped) {
        std::lock_guard lock(mutex_);
        capturing_ = false;
      }
      SourceEvent::Kind kind = SourceEvent::Kind::kOther;
      if (id == EventId::kCaptureStarted || id == EventId::kRtFromFileStarted) kind = SourceEvent::Kind::kCaptureStarted;
      if (id == EventId::kCaptureStopped || id == EventId::kRtFromFileStopped) kind = SourceEvent::Kind::kCaptureStopped;
      PushEvent(kind, ToString(id));
    } else if (packet.type == PacketType::kData && !handshake) {
      last_data = Clock::now();
      HandleFrame(DecodeDataPacket(packet));
    }
  };
  // Next packet of any type, waiting until `deadline`; nullopt on timeout.
  auto read_packet = [&](Clock::time_point deadline) -> std::optional<Packet> {
    while (true) {
      if (auto packet = reader.Next()) return packet;
      if (stop_) throw Stopping();
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return std::nullopt;
      // The UDP socket only once the stream is requested (a negative fd is ignored by poll).
      pollfd p[3] = {{fd.get(), POLLIN, 0}, {wake_fd_, POLLIN, 0}, {handshake ? -1 : udp.get(), POLLIN, 0}};
      if (::poll(p, 3, static_cast<int>(std::min<long long>(left, 50))) <= 0) continue;
      if (p[1].revents & POLLIN) {
        std::uint64_t count = 0;
        [[maybe_unused]] const ssize_t r = ::read(wake_fd_, &count, sizeof(count));
        if (stop_) throw Stopping();
        if (!handshake) return std::nullopt;  // let the caller look at posted commands
      }
      if (p[0].revents & (POLLIN | POLLHUP | POLLERR)) {
        const ssize_t n = ::recv(fd.get(), buffer, sizeof(buffer), MSG_DONTWAIT);
        if (n == 0) throw ConnectionLost("the tracker closed the connection");
        if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
          throw ConnectionLost(std::string("receive failed: ") + std::strerror(errno));
        if (n > 0) {
          reader.Feed(buffer, static_cast<std::size_t>(n));
          continue;  // TCP first: an event is handled before the frames that arrived with it
        }
      }
      if (p[2].revents & POLLIN) {
        // Bounded batch, then back to poll (level-triggered), so TCP and commands are not starved.
        if (ReceiveDatagrams(udp.get(), datagram, 64) > 0) last_data = Clock::now();
      }
    }
  };
  // The reply to a command: the next Command/Error/XML/C3D packet, handling events and frames
  // that arrive first. A missing reply desynchronises request/reply pairing: the caller drops
  // the connection.
  auto await_reply = [&](const std::string& what) -> Packet {
    const auto deadline = Clock::now() + options_.command_timeout;
    while (true) {
      std::optional<Packet> packet = read_packet(deadline);
      if (!packet) {
        if (Clock::now() < deadline) continue;
        throw ConnectionLost("no reply to '" + what + "' within " + std::to_string(options_.command_timeout.count()) + " ms");
      }
      if (packet->type == PacketType::kEvent || packet->type == PacketType::kData ||
          packet->type == PacketType::kNoMoreData) {
        dispatch(*packet);
        if (handshake && packet->type == PacketType::kEvent && what == "GetState") return *packet;
        continue;
      }
      return *packet;
    }
  };
  auto send = [&](const std::string& text) {
    if (!SendAll(fd.get(), EncodeCommand(text), static_cast<int>(options_.command_timeout.count())))
      throw ConnectionLost("cannot send '" + text + "' to the tracker");
  };

  // Handshake ---------------------------------------------------------------------------------
  const Packet greeting = await_reply("greeting");
  const std::string_view welcome = "QTM RT Interface connected";
  if (greeting.type == PacketType::kError) throw ConnectionLost("the tracker refused the connection: " + std::string(greeting.Text()));
  if (greeting.type != PacketType::kCommand || greeting.Text().substr(0, welcome.size()) != welcome)
    throw ProtocolError("expected the greeting '" + std::string(welcome) + ".', got '" + std::string(greeting.Text()) + "'",
                        greeting.offset);
  int version = 0;
  for (int minor = options_.max_version_minor; minor >= options_.min_version_minor && version == 0; --minor) {
    const std::string request = "Version 1." + std::to_string(minor);
    send(request);
    const Packet reply = await_reply(request);
    if (reply.type == PacketType::kCommand && reply.Text() == "Version set to 1." + std::to_string(minor)) version = minor;
    else if (reply.type != PacketType::kError)
      throw ProtocolError("unexpected reply to '" + request + "': '" + std::string(reply.Text()) + "'", reply.offset);
  }
  if (version == 0)
    throw ConnectionLost("the tracker supports none of protocol versions 1." + std::to_string(options_.min_version_minor) +
                         " to 1." + std::to_string(options_.max_version_minor));
  send("GetState");
  if (await_reply("GetState").type != PacketType::kEvent) throw ProtocolError("GetState must be answered by an Event packet", 0);
  send("GetParameters General 3D Analog");
  const Packet xml = await_reply("GetParameters");
  if (xml.type != PacketType::kXml)
    throw ProtocolError("GetParameters answered with a " + std::string(ToString(xml.type)) + " packet: '" +
                            std::string(xml.Text()) + "'",
                        xml.offset);
  StreamDescription description;
  try {
    description = ParseParametersXml(xml.Text());
    if (!(description.rate_hz > 0)) throw ProtocolError("the parameters carry no General/Frequency", xml.offset);
  } catch (const ProtocolError& e) {
    throw ParametersRefused("the tracker's parameters cannot be recorded: " + e.detail(), xml.offset);
  }
  description.unlabelled = options_.unlabelled;
  if (options_.unlabelled) description.marker_names.clear();
  if (!options_.analog) description.analog.clear();
  std::string components = options_.unlabelled ? "3DNoLabelsRes" : "3DRes";
  if (options_.analog) components += " Analog";
  if (options_.timecode) components += " Timecode";
  std::string udp_target;
  if (udp.valid()) {
    std::lock_guard lock(mutex_);
    udp_target = "UDP:" + std::to_string(stats_.udp_port) + " ";
  }
  send("StreamFrames AllFrames " + udp_target + components);
  bool reconnected = false;
  shape_.emplace(description);  // what every frame of this connection must look like
  {
    channel_.UpdateStatus([](SourceStatus& status) { status.refused.clear(); });
    std::lock_guard lock(mutex_);
    description_ = std::move(description);
    stats_.version_minor = version;
    reconnected = stats_.connections > 0;
    ++stats_.connections;
    connected_ = true;
  }
  handshake = false;
  SetState(SourceState::kStreaming, "streaming from " + options_.host + ":" + std::to_string(options_.port) +
                                        " (protocol 1." + std::to_string(version) + ")" +
                                        (udp_target.empty() ? "" : ", data over " + udp_target.substr(0, udp_target.size() - 1)));
  if (reconnected) PushEvent(SourceEvent::Kind::kReconnected, "reconnected to " + options_.host);
  last_data = Clock::now();

  // Streaming ---------------------------------------------------------------------------------
  while (true) {
    std::shared_ptr<Command> command;
    {
      std::lock_guard lock(mutex_);
      if (!commands_.empty()) {
        command = commands_.front();
        commands_.pop_front();
      }
    }
    if (command) {
      bool ok = true;
      try {
        for (std::size_t i = 0; i < command->texts.size() && ok; ++i) {
          send(command->texts[i]);
          const Packet reply = await_reply(command->texts[i]);
          // QTM answers a second TakeControl with "You are already master" (the SDK accepts both).
          ok = reply.type == PacketType::kCommand &&
               (reply.Text() == command->expected[i] ||
                (command->expected[i] == "You are now master" && reply.Text() == "You are already master"));
          if (!ok) {
            Log().warn("QTM client: '{}' answered '{}'", command->texts[i], reply.Text());
            std::lock_guard lock(mutex_);
            last_command_error_ = "'" + command->texts[i] + "' answered '" + std::string(reply.Text()) + "'";
          }
        }
      } catch (...) {
        command->done.set_value(false);
        throw;
      }
      command->done.set_value(ok);
      continue;
    }
    std::optional<Packet> packet = read_packet(Clock::now() + std::chrono::milliseconds(50));
    if (packet) {
      if (packet->type == PacketType::kError)
        Log().warn("QTM client: the tracker reports an error: {}", packet->Text());
      dispatch(*packet);
    }
    bool may_stall = false;
    {
      std::lock_guard lock(mutex_);
      may_stall = capturing_;
    }
    may_stall = may_stall && channel_.state() == SourceState::kStreaming;
    if (may_stall && Clock::now() - last_data > options_.stall_timeout)
      SetState(SourceState::kStalled, "no frames for " + std::to_string(options_.stall_timeout.count()) + " ms");
  }
}

}  // namespace facecap::acq::qtm

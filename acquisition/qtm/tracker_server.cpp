#include "acquisition/qtm/tracker_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "acquisition/qtm/parameters_xml.h"
#include "acquisition/qtm/tracker_internal.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/take_info.h"
#include "core/io/c3d.h"
#include "core/io/registry.h"
#include "core/log.h"
#include "core/options.h"

namespace facecap::acq::qtm {

namespace {

sockaddr_in MakeAddress(const std::string& host, std::uint16_t port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1)
    throw OptionsError("bind_address = " + host + " must be an IPv4 address (e.g. 127.0.0.1 or 0.0.0.0)");
  return addr;
}

bool IsLoopback(const sockaddr_in& addr) { return (ntohl(addr.sin_addr.s_addr) >> 24) == 127; }

std::uint16_t BoundPort(int fd) {
  sockaddr_in addr{};
  socklen_t len = sizeof(addr);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  return ntohs(addr.sin_port);
}

}  // namespace

TrackerFaults TrackerFaults::Parse(const std::string& spec) {
  TrackerFaults faults;
  std::stringstream in(spec);
  for (std::string item; std::getline(in, item, ',');) {
    if (item.empty()) continue;
    const std::size_t colon = item.find(':');
    if (colon == std::string::npos) throw OptionsError("fault '" + item + "' must be name:value");
    const std::string name = Lower(item.substr(0, colon));
    const std::string value = item.substr(colon + 1);
    char* end = nullptr;
    const double number = std::strtod(value.c_str(), &end);
    if (end == value.c_str() || *end != '\0') throw OptionsError("fault '" + item + "' needs a number after ':'");
    if (name == "drop") faults.drop = number;
    else if (name == "disconnect-after") faults.disconnect_after_s = number;
    else if (name == "jitter-ms") faults.jitter_ms = number;
    else if (name == "corrupt") faults.corrupt = number;
    else if (name == "seed") faults.seed = static_cast<std::uint64_t>(number);
    else throw OptionsError("unknown fault '" + name + "' (known: drop, disconnect-after, jitter-ms, corrupt, seed)");
  }
  faults.Check();
  return faults;
}

void TrackerFaults::Check() const {
  CheckOption(drop >= 0 && drop <= 1, "faults", "drop", drop, "must be in [0, 1]");
  CheckOption(corrupt >= 0 && corrupt <= 1, "faults", "corrupt", corrupt, "must be in [0, 1]");
  CheckOption(disconnect_after_s >= 0, "faults", "disconnect_after_s", disconnect_after_s, "must be >= 0");
  CheckOption(jitter_ms >= 0 && jitter_ms <= 1000, "faults", "jitter_ms", jitter_ms, "must be in [0, 1000]");
}

void EmulatedTrackerOptions::Check() const {
  CheckOption(max_clients >= 1 && max_clients <= 64, "EmulatedTrackerOptions", "max_clients", max_clients,
              "must be in [1, 64]");
  CheckOption(capture_start_delay_s >= 0 && capture_start_delay_s <= 10, "EmulatedTrackerOptions",
              "capture_start_delay_s", capture_start_delay_s, "must be in [0, 10] s");
  CheckOption(pause_between_takes_s >= 0, "EmulatedTrackerOptions", "pause_between_takes_s", pause_between_takes_s,
              "must be >= 0");
  CheckOption(cameras >= 0 && cameras <= 100, "EmulatedTrackerOptions", "cameras", cameras, "must be in [0, 100]");
  CheckOption(send_timeout_ms > 0, "EmulatedTrackerOptions", "send_timeout_ms", send_timeout_ms, "must be > 0");
  CheckOption(handshake_timeout_ms > 0, "EmulatedTrackerOptions", "handshake_timeout_ms", handshake_timeout_ms,
              "must be > 0");
  CheckOption(max_send_queue_bytes >= (64u << 10), "EmulatedTrackerOptions", "max_send_queue_bytes",
              max_send_queue_bytes, "must be >= 65536 (a Data packet must fit)");
  CheckOption(port != 1, "EmulatedTrackerOptions", "port", port, "must be 0 (ephemeral) or > 1");
  MakeAddress(bind_address, 0);
  faults.Check();
}

EmulatedTracker::EmulatedTracker(std::vector<core::Take> takes, EmulatedTrackerOptions options)
    : takes_(std::move(takes)), options_(std::move(options)) {
  options_.Check();
  if (takes_.empty()) throw Error("the emulated tracker needs at least one take to serve");
  const core::Take& first = takes_.front();
  const auto unlabelled = [](const core::Take& take) {
    const auto it = take.metadata.find("labelling");
    return it != take.metadata.end() && it->second == "unlabelled";
  };
  description_.unlabelled = unlabelled(first);
  for (const core::Take& take : takes_) {
    if (!(take.rate_hz > 0)) throw Error("a take to serve has frame rate " + std::to_string(take.rate_hz) + "; it must be > 0");
    if (unlabelled(take) != description_.unlabelled)
      throw Error("the takes to serve mix labelled and unlabelled data; serve them in separate sessions");
    if (take.rate_hz != first.rate_hz)
      throw Error("all takes served in one session must share one frame rate (QTM sends one General/Frequency)");
    // Unlabelled tracks have no names to share: each take may have its own number of tracks.
    if (!description_.unlabelled && take.marker_names != first.marker_names)
      throw Error("all labelled takes served in one session must share marker names (QTM sends one label list)");
  }
  description_.rate_hz = first.rate_hz;
  if (!description_.unlabelled) description_.marker_names = first.marker_names;
  const auto devices = AnalogDevices(first);
  for (std::size_t d = 0; d < devices.size(); ++d)
    for (const int c : devices[d])
      description_.analog.push_back({first.analog[static_cast<std::size_t>(c)].name,
                                     first.analog[static_cast<std::size_t>(c)].unit,
                                     first.analog[static_cast<std::size_t>(c)].rate_hz,
                                     static_cast<std::uint32_t>(d + 1)});
}

EmulatedTracker::~EmulatedTracker() { Stop(); }

void EmulatedTracker::Start() {
  if (running_) return;
  UniqueFd listen_fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!listen_fd.valid()) throw IoError(std::string("cannot create a TCP socket: ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(listen_fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  const sockaddr_in addr = MakeAddress(options_.bind_address, options_.port);
  if (::bind(listen_fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0 ||
      ::listen(listen_fd.get(), 16) != 0)
    throw IoError("cannot listen on " + options_.bind_address + ":" + std::to_string(options_.port) + ": " +
                  std::strerror(errno) + " (is another tracker running? use port 0 for any free port)");
  port_ = BoundPort(listen_fd.get());
  // UDP streams leave from the server's own address (its bind rule), never from all interfaces.
  UniqueFd data_fd(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  const sockaddr_in data_addr = MakeAddress(options_.bind_address, 0);
  if (!data_fd.valid() || ::bind(data_fd.get(), reinterpret_cast<const sockaddr*>(&data_addr), sizeof(data_addr)) != 0)
    throw IoError("cannot bind the UDP data socket to " + options_.bind_address + ": " + std::strerror(errno));
  UniqueFd udp_fd(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (options_.discovery) {
    // Clients broadcast discovery requests, which a socket bound to 127.0.0.1 never receives: a
    // loopback tracker listens on every address and answers only this machine (DiscoveryAnswers).
    sockaddr_in uaddr = MakeAddress(options_.bind_address, options_.discovery_port);
    if (IsLoopback(uaddr)) uaddr.sin_addr.s_addr = htonl(INADDR_ANY);
    ::setsockopt(udp_fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    ::setsockopt(udp_fd.get(), SOL_SOCKET, SO_BROADCAST, &one, sizeof(one));
    if (::bind(udp_fd.get(), reinterpret_cast<const sockaddr*>(&uaddr), sizeof(uaddr)) != 0)
      throw IoError("cannot bind discovery to " + options_.bind_address + ":" + std::to_string(options_.discovery_port) +
                    ": " + std::strerror(errno));
    discovery_port_ = BoundPort(udp_fd.get());
  }
  listen_fd_ = listen_fd.Release();
  udp_fd_ = udp_fd.Release();
  data_fd_ = data_fd.Release();
  {
    std::lock_guard lock(mutex_);
    running_ = true;
    if (options_.autostart) {
      auto_pending_ = true;
      auto_start_at_ = Clock::now();
    }
  }
  accept_thread_ = std::thread([this] { AcceptLoop(); });
  clock_thread_ = std::thread([this] { ClockLoop(); });
  if (options_.discovery) discovery_thread_ = std::thread([this] { DiscoveryLoop(); });
  Log().info("emulated QTM tracker on {}:{} ({} takes, {} markers at {} Hz)", options_.bind_address, port_,
             takes_.size(), description_.marker_names.size(), description_.rate_hz);
}

void EmulatedTracker::Stop() {
  {
    std::lock_guard lock(mutex_);
    if (!running_) return;
  }
  // QTM's last word to every client before the sockets close (queued at once: a 9-byte event
  // fits any socket that is still reading).
  Broadcast(EncodeEvent(EventId::kQtmShuttingDown));
  {
    std::lock_guard lock(mutex_);
    running_ = false;
    for (const auto& client : clients_) client->Close();
  }
  cv_.notify_all();
  for (std::thread* t : {&accept_thread_, &clock_thread_, &discovery_thread_})
    if (t->joinable()) t->join();
  // The acceptor has exited, so client_threads_ no longer changes.
  for (auto& [thread, client] : client_threads_) {
    client->Close();
    if (thread.joinable()) thread.join();
  }
  client_threads_.clear();
  UniqueFd(listen_fd_).Reset();
  UniqueFd(udp_fd_).Reset();
  UniqueFd(data_fd_).Reset();
  listen_fd_ = udp_fd_ = data_fd_ = -1;
}

bool EmulatedTracker::capturing() const {
  std::lock_guard lock(mutex_);
  return capturing_;
}

StreamDescription EmulatedTracker::description() const {
  std::lock_guard lock(mutex_);
  return description_;
}

int EmulatedTracker::client_count() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(clients_.size());
}

bool EmulatedTracker::WaitUntilFinished(std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return finished_ && !capturing_; });
}

bool EmulatedTracker::StartCapture() {
  std::lock_guard lock(mutex_);
  if (capturing_ || !running_) return false;
  start_requested_ = true;
  cv_.notify_all();
  return true;
}

std::vector<std::string> EmulatedTracker::ControlCommands() const {
  std::lock_guard lock(mutex_);
  return {control_commands_.begin(), control_commands_.end()};
}

std::uint64_t EmulatedTracker::control_command_count() const {
  std::lock_guard lock(mutex_);
  return control_command_count_;
}

bool EmulatedTracker::StopCapture() {
  std::lock_guard lock(mutex_);
  if (!capturing_) return false;
  stop_requested_ = true;
  cv_.notify_all();
  return true;
}

void EmulatedTracker::Broadcast(const std::string& bytes) {
  std::vector<std::shared_ptr<Client>> targets;
  {
    std::lock_guard lock(mutex_);
    targets = clients_;
  }
  const auto packet = std::make_shared<const std::string>(bytes);
  for (const auto& client : targets) client->Enqueue(packet, Client::Kind::kReply);
}

void EmulatedTracker::AcceptLoop() {
  while (true) {
    {
      std::lock_guard lock(mutex_);
      if (!running_) return;
    }
    // Join the threads of connections that have ended, so reconnecting clients do not pile up.
    for (auto it = client_threads_.begin(); it != client_threads_.end();) {
      if (it->second->done) {
        it->first.join();
        it = client_threads_.erase(it);
      } else {
        ++it;
      }
    }
    pollfd p{listen_fd_, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    sockaddr_in peer{};
    socklen_t len = sizeof(peer);
    UniqueFd fd(::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC));
    if (!fd.valid()) continue;
    ConfigureStreamSocket(fd.get());
    char text[INET_ADDRSTRLEN] = {};
    ::inet_ntop(AF_INET, &peer.sin_addr, text, sizeof(text));
    const std::string peer_name = std::string(text) + ":" + std::to_string(ntohs(peer.sin_port));
    bool refused = false;
    {
      std::lock_guard lock(mutex_);
      refused = static_cast<int>(clients_.size()) >= options_.max_clients;
    }
    if (refused) {
      Log().warn("emulated tracker: refusing {} (already {} clients)", peer_name, options_.max_clients);
      // A fresh socket's buffer takes this short packet at once; never wait for a hostile peer.
      SendAll(fd.get(), EncodeError("Connection refused. Max number of clients reached."), 1);
      continue;  // fd closes here
    }
    std::shared_ptr<Client> client;
    try {
      client = std::make_shared<Client>(std::move(fd), options_.max_send_queue_bytes, &frames_dropped_behind_);
    } catch (const Error& e) {
      Log().warn("emulated tracker: refusing {}: {}", peer_name, e.what());
      continue;
    }
    client->peer = peer_name;
    client->peer_addr = peer;
    // Queued before the client is visible to Broadcast, so the greeting is always its first packet.
    client->Send(EncodeCommand("QTM RT Interface connected."));
    {
      std::lock_guard lock(mutex_);
      clients_.push_back(client);
    }
    client_threads_.emplace_back(std::thread([this, client] { ClientLoop(client); }), client);
  }
}

void EmulatedTracker::ClockLoop() {
  std::mt19937_64 rng(options_.faults.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const TrackerFaults& faults = options_.faults;
  bool warned_udp_size = false;
  std::unique_lock lock(mutex_);
  while (running_) {
    const bool due = start_requested_ || (auto_pending_ && Clock::now() >= auto_start_at_);
    if (!due) {
      cv_.wait_for(lock, std::chrono::milliseconds(20));
      continue;
    }
    if (next_take_ >= takes_.size()) next_take_ = 0;  // an explicit Start after the last take
    current_take_ = next_take_;
    const core::Take& take = takes_[current_take_];
    capturing_ = true;
    any_capture_ = true;
    finished_ = false;
    capture_from_file_ = start_requested_ && from_file_requested_;
    from_file_requested_ = false;
    start_requested_ = stop_requested_ = auto_pending_ = false;
    const double rate_hz = description_.rate_hz;  // a settings packet changes it between captures only
    const std::int64_t frame_count = ServedFrameCount(take, rate_hz);
    state_ = capture_from_file_ ? EventId::kRtFromFileStarted : EventId::kCaptureStarted;
    lock.unlock();
    Broadcast(EncodeEvent(capture_from_file_ ? EventId::kRtFromFileStarted : EventId::kCaptureStarted));
    Log().info("emulated tracker: capture {} started ({} frames at {} Hz)", current_take_ + 1, frame_count, rate_hz);
    // Hardware that runs with the capture (the session's audio, played into a sound card) is
    // told when frame 0 is due: after the start delay, which the first deadline below waits out.
    const auto start = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(options_.capture_start_delay_s));
    if (options_.on_capture_started) options_.on_capture_started(current_take_, start);
    std::map<std::string, SharedPacket> cache;  // component list → packet, per frame
    bool interrupted = false;
    for (std::int64_t row = 0; row < frame_count && !interrupted; ++row) {
      // Deadlines count from the capture start, so late frames (jitter, slow sends) never drift.
      auto deadline = start + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(static_cast<double>(row) / rate_hz));
      if (faults.jitter_ms > 0)
        deadline += std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double, std::milli>(unit(rng) * faults.jitter_ms));
      lock.lock();
      interrupted = cv_.wait_until(lock, deadline, [&] { return !running_ || stop_requested_; });
      if (interrupted) {
        lock.unlock();
        break;
      }
      last_frame_ = MakeFrame(take, row, rate_hz);
      const ServedFrame& frame = *last_frame_;
      ++frames_served_;
      const bool drop = faults.drop > 0 && unit(rng) < faults.drop;
      std::vector<std::shared_ptr<Client>> targets;
      if (!drop)
        for (const auto& client : clients_)
          if (client->streaming && row % client->divisor == 0) targets.push_back(client);
      cache.clear();
      for (const auto& client : targets) {
        auto [it, inserted] = cache.try_emplace(client->components_key);
        if (inserted) it->second = std::make_shared<const std::string>(EncodeDataPacket(frame.frame, client->components, &frame.analog_latest));
      }
      // Snapshot what each target needs while the lock is held; send without it.
      std::vector<std::tuple<std::shared_ptr<Client>, SharedPacket, bool, sockaddr_in>> sends;
      for (const auto& client : targets)
        sends.emplace_back(client, cache[client->components_key], client->udp, client->udp_target);
      lock.unlock();
      if (drop) ++frames_dropped_;
      for (auto& [client, packet, udp, target] : sends) {
        if (faults.corrupt > 0 && unit(rng) < faults.corrupt) {
          std::string damaged = *packet;  // this client's copy only
          const int bytes = 1 + static_cast<int>(unit(rng) * 4);
          for (int b = 0; b < bytes; ++b)
            damaged[static_cast<std::size_t>(unit(rng) * static_cast<double>(damaged.size())) % damaged.size()] =
                static_cast<char>(rng());
          packet = std::make_shared<const std::string>(std::move(damaged));
        }
        if (udp) {
          // Best effort, as UDP is: a full socket buffer loses the frame (the client sees a gap).
          if (::sendto(data_fd_, packet->data(), packet->size(), MSG_DONTWAIT,
                       reinterpret_cast<const sockaddr*>(&target), sizeof(target)) < 0 &&
              errno == EMSGSIZE && !warned_udp_size) {
            Log().warn("emulated tracker: a {}-byte Data packet does not fit one UDP datagram; stream over TCP instead",
                       packet->size());
            warned_udp_size = true;
          }
        } else {
          client->Enqueue(std::move(packet), Client::Kind::kData);  // never waits: a slow client loses its own frames
        }
      }
    }
    lock.lock();
    capturing_ = false;
    const bool from_file = capture_from_file_;
    const bool then_close = close_after_stop_;
    close_after_stop_ = false;
    state_ = then_close ? EventId::kConnectionClosed : from_file ? EventId::kRtFromFileStopped : EventId::kCaptureStopped;
    const bool stopped_by_command = stop_requested_;
    stop_requested_ = false;
    next_take_ = current_take_ + 1;
    finished_ = next_take_ >= takes_.size() && !options_.loop;
    if (options_.autostart && !stopped_by_command && !finished_) {
      auto_pending_ = true;
      auto_start_at_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(options_.pause_between_takes_s));
    }
    lock.unlock();
    Broadcast(EncodeEvent(from_file ? EventId::kRtFromFileStopped : EventId::kCaptureStopped));
    if (then_close) Broadcast(EncodeEvent(EventId::kConnectionClosed));
    cv_.notify_all();
    lock.lock();
  }
}

bool DiscoveryAnswers(const std::string& bind_address, const sockaddr_in& from) {
  if (!IsLoopback(MakeAddress(bind_address, 0))) return true;  // a wider bind was asked for
  if (IsLoopback(from)) return true;
  // A sender on this machine: a datagram from one of its own addresses (bind to it to find out).
  UniqueFd probe(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  sockaddr_in local = from;
  local.sin_port = 0;
  return probe.valid() && ::bind(probe.get(), reinterpret_cast<const sockaddr*>(&local), sizeof(local)) == 0;
}

void EmulatedTracker::DiscoveryLoop() {
  std::uint8_t buffer[512];
  while (true) {
    {
      std::lock_guard lock(mutex_);
      if (!running_) return;
    }
    pollfd p{udp_fd_, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    sockaddr_in from{};
    socklen_t len = sizeof(from);
    const ssize_t n = ::recvfrom(udp_fd_, buffer, sizeof(buffer), 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n <= 0 || !DiscoveryAnswers(options_.bind_address, from)) continue;
    try {
      const std::uint16_t reply_port = DecodeDiscoverRequest(std::span(buffer, static_cast<std::size_t>(n)));
      DiscoverReply reply;
      reply.info = options_.host_name + ", QTM 2.x (facecap emulator), " + std::to_string(options_.cameras) + " cameras";
      reply.base_port = static_cast<std::uint16_t>(port_ - 1);
      const std::string bytes = EncodeDiscoverReply(reply);
      from.sin_port = htons(reply_port);
      // A client takes the reply's source as the tracker's address. A loopback tracker answers a
      // broadcast from its own bind address (the data socket's), never from the interface the
      // broadcast came in on, where nothing listens.
      const int reply_fd = IsLoopback(MakeAddress(options_.bind_address, 0)) ? data_fd_ : udp_fd_;
      ::sendto(reply_fd, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&from), sizeof(from));
    } catch (const Error& e) {
      Log().debug("emulated tracker: ignoring a datagram that is not a discover request: {}", e.what());
    }
  }
}

}  // namespace facecap::acq::qtm

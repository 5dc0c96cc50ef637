// One connection of the emulated tracker: its bounded send queue and its thread (commands in,
// queued packets out), and the socket-less CommandProbe the command fuzzer drives.
#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "acquisition/qtm/tracker_internal.h"
#include "core/error.h"
#include "core/log.h"

namespace facecap::acq::qtm {

EmulatedTracker::Client::Client(UniqueFd socket, std::size_t max_queue_bytes, std::atomic<std::uint64_t>* dropped_total)
    : fd_(std::move(socket)),
      wake_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)),
      max_queue_bytes_(max_queue_bytes),
      dropped_total_(dropped_total) {
  if (!wake_.valid()) throw IoError(std::string("cannot create an eventfd for a client: ") + std::strerror(errno));
}

EmulatedTracker::Client::~Client() = default;

bool EmulatedTracker::Client::Enqueue(SharedPacket packet, Kind kind) {
  std::lock_guard lock(queue_mutex_);
  if (!open || !fd_.valid()) return false;
  if (kind == Kind::kData && queued_ + packet->size() > max_queue_bytes_) {
    ++frames_dropped;
    if (dropped_total_) ++*dropped_total_;
    return false;
  }
  // Replies to its own commands stay within max + one reply (commands are read only below max);
  // events from elsewhere past twice that mean the client has stopped reading.
  if (kind == Kind::kReply && queued_ > 2 * max_queue_bytes_) {
    Log().warn("emulated tracker: closing {}: {} bytes wait for it (it is not reading)", peer, queued_);
    CloseLocked();
    return false;
  }
  if (queue_.empty()) last_progress_ = Clock::now();
  queued_ += packet->size();
  queue_.push_back(std::move(packet));
  if (!WriteLocked()) {
    CloseLocked();
    return false;
  }
  if (!queue_.empty()) Wake();  // the client's thread writes the rest when the socket drains
  return true;
}

bool EmulatedTracker::Client::Flush() {
  std::lock_guard lock(queue_mutex_);
  if (!fd_.valid()) return false;
  if (WriteLocked()) return true;
  CloseLocked();
  return false;
}

bool EmulatedTracker::Client::WriteLocked() {
  while (!queue_.empty()) {
    const std::string& front = *queue_.front();
    const ssize_t n = ::send(fd_.get(), front.data() + front_sent_, front.size() - front_sent_, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno == EAGAIN || errno == EWOULDBLOCK;
    }
    const auto sent = static_cast<std::size_t>(n);
    front_sent_ += sent;
    queued_ -= sent;
    if (sent > 0) last_progress_ = Clock::now();
    if (front_sent_ == front.size()) {
      queue_.pop_front();
      front_sent_ = 0;
    }
  }
  return true;
}

std::size_t EmulatedTracker::Client::queued_bytes() const {
  std::lock_guard lock(queue_mutex_);
  return queued_;
}

bool EmulatedTracker::Client::Stalled(Clock::time_point now, std::chrono::milliseconds timeout) const {
  std::lock_guard lock(queue_mutex_);
  return !queue_.empty() && now - last_progress_ >= timeout;
}

void EmulatedTracker::Client::Close() {
  std::lock_guard lock(queue_mutex_);
  CloseLocked();
}

void EmulatedTracker::Client::CloseLocked() {
  open = false;
  if (fd_.valid()) ::shutdown(fd_.get(), SHUT_RDWR);
  Wake();
}

void EmulatedTracker::Client::Release() {
  std::lock_guard lock(queue_mutex_);
  open = false;
  fd_.Reset();
  queue_.clear();
  queued_ = front_sent_ = 0;
}

void EmulatedTracker::Client::Wake() const {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof(one));  // EAGAIN: already awake
}

void EmulatedTracker::Client::DrainWake() const {
  std::uint64_t count = 0;
  [[maybe_unused]] const ssize_t n = ::read(wake_.get(), &count, sizeof(count));
}

void EmulatedTracker::ClientLoop(std::shared_ptr<Client> client) {
  Log().debug("emulated tracker: client {} connected", client->peer);
  PacketReader reader(1u << 20);  // commands are short; a client sending megabytes is broken
  char buffer[65536];
  const double disconnect_after = options_.faults.disconnect_after_s;
  const auto handshake_deadline = client->connected_at + std::chrono::milliseconds(options_.handshake_timeout_ms);
  const auto send_timeout = std::chrono::milliseconds(options_.send_timeout_ms);
  bool peer_closed = false, grace_read = false;
  while (client->open) {
    {
      std::lock_guard lock(mutex_);
      if (!running_) break;
    }
    const auto now = Clock::now();
    if (disconnect_after > 0 && std::chrono::duration<double>(now - client->connected_at).count() >= disconnect_after) {
      Log().info("emulated tracker: fault disconnect-after closes {}", client->peer);
      break;
    }
    if (client->Stalled(now, send_timeout)) {
      Log().warn("emulated tracker: closing {}: it took nothing for {} ms", client->peer, options_.send_timeout_ms);
      break;
    }
    // Commands already buffered are handled before reading more, and only while the client keeps
    // up with its replies: one that does not read them is simply not read either.
    bool keep = true;
    try {
      while (keep && client->accepts_commands()) {
        const std::optional<Packet> packet = reader.Next();
        if (!packet) break;
        if (packet->type == PacketType::kXml) {  // a <QTM_Settings> packet
          client->handshaken = true;
          keep = HandleSettings(*client, packet->Text());
          continue;
        }
        if (packet->type != PacketType::kCommand) {
          client->Send(EncodeError("Parse Error"));
          continue;
        }
        client->handshaken = true;
        keep = HandleCommand(*client, packet->Text());
      }
    } catch (const Error& e) {  // framing lost: nothing after this can be trusted
      Log().warn("emulated tracker: closing {}: {}", client->peer, e.what());
      client->Send(EncodeError("Parse Error"));
      keep = false;
    }
    if (!keep || peer_closed) {
      client->Flush();  // the last replies, as far as the socket takes them now
      break;
    }
    if (!client->handshaken && now >= handshake_deadline) {
      // A command that arrived before the deadline counts even when this thread is late to read it
      // (once: a peer trickling bytes does not buy more time).
      const ssize_t n = grace_read ? -1 : ::recv(client->fd(), buffer, sizeof(buffer), MSG_DONTWAIT);
      grace_read = true;
      if (n > 0) {
        reader.Feed(buffer, static_cast<std::size_t>(n));
        continue;
      }
      Log().info("emulated tracker: closing {}: no command within {} ms of connecting", client->peer,
                 options_.handshake_timeout_ms);
      break;
    }
    const bool reading = client->accepts_commands();
    pollfd p[2] = {{client->fd(), static_cast<short>((reading ? POLLIN : 0) | (client->queued_bytes() > 0 ? POLLOUT : 0)), 0},
                   {client->wake_fd(), POLLIN, 0}};
    // Bounded so Stop(), the handshake deadline and the stall check are seen in time.
    if (::poll(p, 2, 50) <= 0) continue;
    if (p[1].revents & POLLIN) client->DrainWake();
    if ((p[0].revents & (POLLOUT | POLLERR | POLLHUP)) && !client->Flush()) break;
    if (p[0].revents & (POLLIN | POLLHUP | POLLERR)) {
      if (!reading) continue;
      const ssize_t n = ::recv(client->fd(), buffer, sizeof(buffer), MSG_DONTWAIT);
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) continue;
      if (n <= 0) {
        peer_closed = true;  // answer what it sent before closing (loop once more)
        continue;
      }
      reader.Feed(buffer, static_cast<std::size_t>(n));
    }
  }
  {
    std::lock_guard lock(mutex_);
    clients_.erase(std::remove(clients_.begin(), clients_.end(), client), clients_.end());
    if (master_ == client) master_.reset();
  }
  client->Release();
  Log().debug("emulated tracker: client {} disconnected", client->peer);
  client->done = true;
}

// CommandProbe ---------------------------------------------------------------------------------------

EmulatedTracker::CommandProbe::CommandProbe(EmulatedTracker& tracker) : tracker_(tracker) {
  int pair[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair) != 0)
    throw IoError(std::string("cannot create a socket pair: ") + std::strerror(errno));
  peer_fd_ = pair[1];
  client_ = std::make_shared<Client>(UniqueFd(pair[0]), tracker.options_.max_send_queue_bytes);
  client_->peer = "probe";
  std::lock_guard lock(tracker_.mutex_);
  tracker_.clients_.push_back(client_);
}

EmulatedTracker::CommandProbe::~CommandProbe() {
  {
    std::lock_guard lock(tracker_.mutex_);
    tracker_.clients_.erase(std::remove(tracker_.clients_.begin(), tracker_.clients_.end(), client_),
                            tracker_.clients_.end());
    if (tracker_.master_ == client_) tracker_.master_.reset();
  }
  client_->Release();
  ::close(peer_fd_);
}

bool EmulatedTracker::CommandProbe::Run(std::string_view text) {
  client_->handshaken = true;
  return tracker_.HandleCommand(*client_, text);
}

std::vector<Packet> EmulatedTracker::CommandProbe::TakeReplies() {
  std::vector<Packet> packets;
  PacketReader reader(64u << 20);
  char buffer[65536];
  // Alternate writing the queue and reading the other end until both are empty.
  while (true) {
    client_->Flush();
    const ssize_t n = ::recv(peer_fd_, buffer, sizeof(buffer), MSG_DONTWAIT);
    if (n <= 0) break;
    reader.Feed(buffer, static_cast<std::size_t>(n));
    while (const std::optional<Packet> packet = reader.Next()) packets.push_back(*packet);
  }
  return packets;
}

}  // namespace facecap::acq::qtm

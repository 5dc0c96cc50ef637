// The emulated tracker facing hostile clients: idle connections, a client that never reads, a
// flood of refused commands, a UDP stream aimed at a third host. Every test waits for events
// (sockets closing, frames arriving, counters moving); the only clocks are generous guards that
// turn a hang into a failure.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "acquisition/qtm/protocol.h"
#include "acquisition/qtm/tracker_server.h"
#include "core/io/c3d.h"
#include "tests/test_support.h"

namespace facecap::acq::qtm {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Guards only: far longer than any of these events takes, so a hang fails instead of blocking.
constexpr auto kGuard = 30s;

core::Take MakeTake(std::int64_t frames, double rate_hz, int markers, std::uint64_t salt) {
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("M" + std::to_string(m + 1));
  core::Take take(names, frames, rate_hz);
  take.first_frame = 1;
  auto rng = test::Rng(salt);
  std::uniform_real_distribution<float> coord(-300, 300);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m) {
      take.Position(f, m) = Eigen::Vector3f(coord(rng), coord(rng), coord(rng));
      take.residuals(f, m) = 0.5f;
      take.flags(f, m) = core::kMeasured;
    }
  return take;
}

sockaddr_in Address(const std::string& host, std::uint16_t port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  ::inet_pton(AF_INET, host.c_str(), &addr.sin_addr);
  return addr;
}

// A client on raw sockets: packets in and out, nothing hidden.
class RawClient {
 public:
  // `local`: bind to this address first; `receive_buffer`: SO_RCVBUF before connecting (0: default).
  RawClient(const std::string& host, std::uint16_t port, const std::string& local = {}, int receive_buffer = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (receive_buffer > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof(receive_buffer));
    if (!local.empty()) {
      const sockaddr_in addr = Address(local, 0);
      if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) return;
    }
    const sockaddr_in addr = Address(host, port);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0;
  }
  ~RawClient() { ::close(fd_); }
  bool connected() const { return connected_; }
  int fd() const { return fd_; }

  void Send(const std::string& bytes) {
    for (std::size_t sent = 0; sent < bytes.size();) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      ASSERT_GT(n, 0) << std::strerror(errno);
      sent += static_cast<std::size_t>(n);
    }
  }
  void Command(const std::string& text) { Send(EncodeCommand(text)); }
  // The next packet, or nullopt on EOF, error or the guard.
  std::optional<Packet> Next() {
    const auto deadline = Clock::now() + kGuard;
    while (true) {
      if (std::optional<Packet> packet = reader_.Next()) return packet;
      const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count());
      if (left <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, std::min(left, 200)) <= 0) continue;
      char buffer[65536];
      const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (n <= 0) return std::nullopt;
      reader_.Feed(buffer, static_cast<std::size_t>(n));
    }
  }
  std::optional<Packet> NextNonData() {
    while (std::optional<Packet> packet = Next())
      if (packet->type != PacketType::kData) return packet;
    return std::nullopt;
  }
  // The reply to a command: events (a capture that autostarts announces itself at any moment)
  // and data frames are skipped.
  std::optional<Packet> NextReply() {
    while (std::optional<Packet> packet = Next())
      if (packet->type != PacketType::kData && packet->type != PacketType::kEvent) return packet;
    return std::nullopt;
  }
  // Reads (and discards) until the server closes the connection; false on the guard.
  bool WaitForClose() {
    const auto deadline = Clock::now() + kGuard;
    while (Clock::now() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 200) <= 0) continue;
      char buffer[65536];
      if (::recv(fd_, buffer, sizeof(buffer), 0) <= 0) return true;
    }
    return false;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  PacketReader reader_{64u << 20};
};

template <typename Pred>
bool WaitFor(Pred pred) {
  const auto deadline = Clock::now() + kGuard;
  while (!pred()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

EmulatedTrackerOptions Options() {
  EmulatedTrackerOptions options;
  options.port = 0;
  options.autostart = false;
  return options;
}

TEST(TrackerServerHostile, IdleConnectionsAreClosedSoTheNextClientIsServed) {
  EmulatedTrackerOptions options = Options();
  options.max_clients = 10;
  options.handshake_timeout_ms = 50;  // small so the test does not wait long; nothing asserts on it
  EmulatedTracker tracker({MakeTake(50, 100.0, 3, 1)}, options);
  tracker.Start();
  // Ten connections that never say anything take every place.
  std::vector<std::unique_ptr<RawClient>> idle;
  for (int i = 0; i < 10; ++i) {
    idle.push_back(std::make_unique<RawClient>("127.0.0.1", tracker.port()));
    ASSERT_TRUE(idle.back()->connected());
  }
  for (std::size_t i = 0; i < idle.size(); ++i) ASSERT_TRUE(idle[i]->WaitForClose()) << "idle connection " << i << " was never closed";
  ASSERT_TRUE(WaitFor([&] { return tracker.client_count() == 0; }));
  // The eleventh client is greeted and served, not refused.
  RawClient next("127.0.0.1", tracker.port());
  ASSERT_TRUE(next.connected());
  const std::optional<Packet> greeting = next.Next();
  ASSERT_TRUE(greeting);
  EXPECT_EQ(greeting->type, PacketType::kCommand);
  EXPECT_EQ(greeting->Text(), "QTM RT Interface connected.");
  next.Command("Version 1.28");
  const std::optional<Packet> version = next.Next();
  ASSERT_TRUE(version);
  EXPECT_EQ(version->Text(), "Version set to 1.28");
  // A client that has spoken is not held to the deadline: it is still served after it.
  next.Command("GetState");
  const std::optional<Packet> state = next.Next();
  ASSERT_TRUE(state);
  EXPECT_EQ(state->type, PacketType::kEvent);
  EXPECT_EQ(tracker.client_count(), 1);
}

TEST(TrackerServerHostile, AClientThatDoesNotReadLosesItsOwnFramesNotAnyoneElses) {
  EmulatedTrackerOptions options = Options();
  options.send_timeout_ms = 600000;  // the slow client is never dropped here: it only loses frames
  options.max_send_queue_bytes = 256u << 10;
  // 20 s of 30 markers at 500 Hz: far longer than the test; the capture C3D is ~3 MB.
  EmulatedTracker tracker({MakeTake(10000, 500.0, 30, 2)}, options);
  tracker.Start();

  // The slow client: a tiny receive buffer, a stream and 50 capture files asked for, never read.
  RawClient slow("127.0.0.1", tracker.port(), {}, 4096);
  ASSERT_TRUE(slow.connected());
  std::string burst = EncodeCommand("Version 1.28") + EncodeCommand("StreamFrames AllFrames 3D");
  for (int i = 0; i < 50; ++i) burst += EncodeCommand("GetCaptureC3D");
  slow.Send(burst);

  RawClient fast("127.0.0.1", tracker.port());
  ASSERT_TRUE(fast.connected());
  ASSERT_TRUE(fast.Next());  // greeting
  fast.Command("Version 1.28");
  ASSERT_TRUE(fast.Next());
  fast.Command("StreamFrames AllFrames 3D");
  ASSERT_TRUE(tracker.StartCapture());

  // Once the slow client's buffers and queue are full, its frames are dropped...
  ASSERT_TRUE(WaitFor([&] { return tracker.frames_dropped_behind() > 0; })) << "the slow client never filled its queue";
  // ...and the fast client goes on receiving every frame, in order, while the slow one is stuck.
  const std::uint64_t dropped_before = tracker.frames_dropped_behind();
  std::optional<std::uint32_t> last;
  int frames = 0;
  while (frames < 300) {
    const std::optional<Packet> packet = fast.Next();
    ASSERT_TRUE(packet) << "the fast client's stream stalled after " << frames << " frames";
    if (packet->type != PacketType::kData) continue;
    const Frame frame = DecodeDataPacket(*packet);
    if (last) {
      ASSERT_EQ(frame.frame_number, *last + 1) << "the fast client lost frames";
    }
    last = frame.frame_number;
    ++frames;
  }
  EXPECT_GT(tracker.frames_dropped_behind(), dropped_before) << "the slow client kept up after all";
  EXPECT_EQ(tracker.client_count(), 2) << "the slow client lost only frames, not its connection";
  tracker.Stop();
}

TEST(TrackerServerHostile, AClientThatTakesNothingIsClosedAfterTheSendTimeout) {
  EmulatedTrackerOptions options = Options();
  options.send_timeout_ms = 200;
  options.max_send_queue_bytes = 64u << 10;
  EmulatedTracker tracker({MakeTake(10000, 500.0, 30, 3)}, options);
  tracker.Start();
  RawClient slow("127.0.0.1", tracker.port(), {}, 4096);
  ASSERT_TRUE(slow.connected());
  std::string burst = EncodeCommand("Version 1.28");
  for (int i = 0; i < 5; ++i) burst += EncodeCommand("GetCaptureC3D");
  slow.Send(burst);
  RawClient fast("127.0.0.1", tracker.port());
  ASSERT_TRUE(fast.connected());
  ASSERT_TRUE(fast.Next());
  fast.Command("Version 1.28");
  ASSERT_TRUE(fast.Next());
  fast.Command("StreamFrames AllFrames 3D");
  ASSERT_TRUE(tracker.StartCapture());
  // The fast client has been answered, so a count of one means the stuck client is gone.
  ASSERT_TRUE(WaitFor([&] { return tracker.client_count() == 1; })) << "the stuck client was never closed";
  // The one left streams on.
  int frames = 0;
  while (frames < 50) {
    const std::optional<Packet> packet = fast.Next();
    ASSERT_TRUE(packet);
    frames += packet->type == PacketType::kData;
  }
}

// `facecap tracker-sim` as a child process, so its memory can be read from /proc.
class TrackerSimProcess {
 public:
  TrackerSimProcess(const std::filesystem::path& file, const std::filesystem::path& log) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string command = std::string("exec '") + FACECAP_CLI + "' tracker-sim --port 0 --wait-for-start --file '" +
                                  file.string() + "' > '" + log.string() + "' 2>&1";
      ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const std::regex listening("on 127\\.0\\.0\\.1:([0-9]+)");
    WaitFor([&] {
      std::smatch match;
      const std::string text = std::filesystem::exists(log) ? test::ReadText(log) : "";
      if (std::regex_search(text, match, listening)) port_ = static_cast<std::uint16_t>(std::stoi(match[1]));
      int status = 0;
      return port_ != 0 || ::waitpid(pid_, &status, WNOHANG) == pid_;
    });
  }
  ~TrackerSimProcess() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  std::uint16_t port() const { return port_; }
  // Resident memory (KiB) from /proc/PID/status.
  long RssKib() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(in, line);)
      if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
    return -1;
  }

 private:
  pid_t pid_ = -1;
  std::uint16_t port_ = 0;
};

// Sends `count` New commands and reads every reply; returns how many were the master-mode refusal.
std::uint64_t FloodWithNew(RawClient& client, std::uint64_t count) {
  std::atomic<std::uint64_t> refused{0};
  std::thread reader([&] {
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::optional<Packet> packet = client.Next();
      if (!packet) return;
      refused += packet->type == PacketType::kError && packet->Text() == "You must be master to issue this command";
    }
  });
  const std::string one = EncodeCommand("New");
  std::string batch;
  for (int i = 0; i < 1000; ++i) batch += one;
  for (std::uint64_t sent = 0; sent < count; sent += 1000) client.Send(batch.substr(0, one.size() * std::min<std::uint64_t>(1000, count - sent)));
  reader.join();
  return refused.load();
}

TEST(TrackerServerHostile, AFloodOfRefusedCommandsDoesNotGrowTheServer) {
  test::TempDir dir;
  io::WriteC3d(MakeTake(100, 100.0, 4, 4), dir / "take.c3d");
  TrackerSimProcess tracker(dir / "take.c3d", dir / "tracker.log");
  ASSERT_NE(tracker.port(), 0) << test::ReadText(dir / "tracker.log");
  RawClient client("127.0.0.1", tracker.port());
  ASSERT_TRUE(client.connected());
  ASSERT_TRUE(client.Next());
  client.Command("Version 1.28");
  ASSERT_TRUE(client.Next());
  // Warm up first, so the allocator's steady state is the baseline.
  ASSERT_EQ(FloodWithNew(client, 20000), 20000u);
  const long before = tracker.RssKib();
  ASSERT_GT(before, 0);
  constexpr std::uint64_t kFlood = 500000;  // 16 MB of history on the code before the bound
  ASSERT_EQ(FloodWithNew(client, kFlood), kFlood) << "every New from a non-master is refused";
  const long after = tracker.RssKib();
  std::printf("tracker-sim RSS %ld KiB before, %ld KiB after %llu refused New commands\n", before, after,
              static_cast<unsigned long long>(kFlood));
  EXPECT_LT(after - before, 6 * 1024) << "the server grew by " << (after - before) << " KiB";
}

TEST(TrackerServerHostile, TheControlHistoryIsBoundedButCounted) {
  EmulatedTracker tracker({MakeTake(20, 100.0, 2, 5)}, Options());
  tracker.Start();
  RawClient client("127.0.0.1", tracker.port());
  ASSERT_TRUE(client.Next());
  constexpr std::uint64_t kCount = 3 * EmulatedTracker::kControlHistory + 7;
  EXPECT_EQ(FloodWithNew(client, kCount), kCount);
  EXPECT_EQ(tracker.control_command_count(), kCount);
  const std::vector<std::string> kept = tracker.ControlCommands();
  EXPECT_EQ(kept.size(), EmulatedTracker::kControlHistory);
  EXPECT_EQ(kept.back(), "new");
}

// A UDP socket on `host` (port 0 = any); -1 when the host cannot be bound (no such address).
int UdpReceiver(const std::string& host, std::uint16_t& port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  const sockaddr_in addr = Address(host, 0);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return -1;
  }
  sockaddr_in bound{};
  socklen_t len = sizeof(bound);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  port = ntohs(bound.sin_port);
  return fd;
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

TEST(TrackerServerHostile, UdpStreamsLeaveFromTheServersAddressAndGoOnlyToTheClient) {
  std::uint16_t third_port = 0, own_port = 0;
  Fd third{UdpReceiver("127.0.0.2", third_port)}, own{UdpReceiver("127.0.0.1", own_port)};
  if (third.fd < 0) GTEST_SKIP() << "cannot bind 127.0.0.2 here (no 127/8 loopback)";
  ASSERT_GE(own.fd, 0);
  EmulatedTrackerOptions options = Options();
  options.bind_address = "127.0.0.3";  // not the client's address, so the datagrams' source tells
  options.autostart = true;
  EmulatedTracker tracker({MakeTake(3000, 100.0, 3, 6)}, options);
  try {
    tracker.Start();
  } catch (const IoError& e) {
    GTEST_SKIP() << "cannot listen on 127.0.0.3 here: " << e.what();
  }
  RawClient client("127.0.0.3", tracker.port(), "127.0.0.1");
  ASSERT_TRUE(client.connected());
  ASSERT_TRUE(client.Next());
  client.Command("Version 1.28");
  const std::optional<Packet> version = client.NextReply();
  ASSERT_TRUE(version);
  ASSERT_EQ(version->Text(), "Version set to 1.28");
  ASSERT_TRUE(WaitFor([&] { return tracker.capturing(); }));

  // Aimed at a third host: refused with an error, and not one datagram goes there.
  client.Command("StreamFrames AllFrames UDP:127.0.0.2:" + std::to_string(third_port) + " 3D");
  pollfd p[2] = {{client.fd(), POLLIN, 0}, {third.fd, POLLIN, 0}};
  ASSERT_GT(::poll(p, 2, static_cast<int>(std::chrono::milliseconds(kGuard).count())), 0) << "neither a reply nor a datagram";
  ASSERT_FALSE(p[1].revents & POLLIN) << "the stream went to the third host";
  const std::optional<Packet> refusal = client.NextReply();
  ASSERT_TRUE(refusal);
  EXPECT_EQ(refusal->type, PacketType::kError);
  EXPECT_NE(std::string(refusal->Text()).find("client's own address (127.0.0.1)"), std::string::npos) << refusal->Text();

  // To the client's own address: served, from the server's address rather than every interface.
  client.Command("StreamFrames AllFrames UDP:" + std::to_string(own_port) + " 3D");
  for (int i = 0; i < 5; ++i) {
    pollfd q{own.fd, POLLIN, 0};
    ASSERT_GT(::poll(&q, 1, static_cast<int>(std::chrono::milliseconds(kGuard).count())), 0) << "no datagram arrived";
    char buffer[65536];
    sockaddr_in from{};
    socklen_t len = sizeof(from);
    ASSERT_GT(::recvfrom(own.fd, buffer, sizeof(buffer), 0, reinterpret_cast<sockaddr*>(&from), &len), 0);
    char text[INET_ADDRSTRLEN] = {};
    ::inet_ntop(AF_INET, &from.sin_addr, text, sizeof(text));
    EXPECT_STREQ(text, "127.0.0.3") << "the data socket is not bound to the server's address";
  }
  char buffer[16];
  EXPECT_LT(::recv(third.fd, buffer, sizeof(buffer), MSG_DONTWAIT), 0) << "a datagram reached the third host";
}

TEST(TrackerServerHostile, UdpRedirectsAreServedOnlyWhenAllowed) {
  std::uint16_t third_port = 0;
  Fd third{UdpReceiver("127.0.0.2", third_port)};
  if (third.fd < 0) GTEST_SKIP() << "cannot bind 127.0.0.2 here (no 127/8 loopback)";
  EmulatedTrackerOptions options = Options();
  options.udp_redirect = true;  // asked for explicitly
  options.autostart = true;
  EmulatedTracker tracker({MakeTake(3000, 100.0, 3, 7)}, options);
  tracker.Start();
  RawClient client("127.0.0.1", tracker.port());
  ASSERT_TRUE(client.Next());
  client.Command("StreamFrames AllFrames UDP:127.0.0.2:" + std::to_string(third_port) + " 3D");
  pollfd q{third.fd, POLLIN, 0};
  ASSERT_GT(::poll(&q, 1, static_cast<int>(std::chrono::milliseconds(kGuard).count())), 0) << "no datagram arrived";
}

TEST(TrackerServerHostile, ADivisorThatWouldWrapToZeroIsAParseError) {
  EmulatedTracker tracker({MakeTake(3000, 100.0, 3, 8)}, Options());
  tracker.Start();
  RawClient client("127.0.0.1", tracker.port());
  ASSERT_TRUE(client.Next());
  for (const char* request : {"StreamFrames FrequencyDivisor:4294967296 3D", "StreamFrames FrequencyDivisor:99999999999 3D"}) {
    client.Command(request);
    const std::optional<Packet> reply = client.Next();
    ASSERT_TRUE(reply) << request;
    EXPECT_EQ(reply->type, PacketType::kError) << request;
    EXPECT_EQ(reply->Text(), "Parse Error") << request;
  }
  // A capture runs and the server is alive (a divisor of 0 would divide by zero on its clock).
  client.Command("StreamFrames FrequencyDivisor:1000000 3D");
  ASSERT_TRUE(tracker.StartCapture());
  ASSERT_TRUE(WaitFor([&] { return tracker.frames_served() > 10; }));
  client.Command("GetState");
  const std::optional<Packet> state = client.NextNonData();
  ASSERT_TRUE(state);
  EXPECT_EQ(state->type, PacketType::kEvent);
}

TEST(TrackerServerHostile, OptionsNameTheirField) {
  EmulatedTrackerOptions options = Options();
  options.handshake_timeout_ms = 0;
  try {
    options.Check();
    FAIL() << "handshake_timeout_ms = 0 accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("handshake_timeout_ms"), std::string::npos) << e.what();
  }
  options = Options();
  options.max_send_queue_bytes = 1000;
  try {
    options.Check();
    FAIL() << "max_send_queue_bytes = 1000 accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("max_send_queue_bytes"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace facecap::acq::qtm

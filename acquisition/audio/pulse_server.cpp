#include "acquisition/audio/pulse_server.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/inotify.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "acquisition/audio/audio_devices.h"
#include "acquisition/audio/pulse_client.h"
#include "core/error.h"
#include "core/options.h"

extern char** environ;

namespace facecap::acq {
namespace {

using Clock = std::chrono::steady_clock;

int MillisecondsLeft(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return static_cast<int>(std::clamp<long long>(left, 0, 60'000));
}

// True once the daemon's process has ended (the pidfd polls readable).
bool Exited(int pidfd, int wait_ms) {
  pollfd fd{pidfd, POLLIN, 0};
  return ::poll(&fd, 1, wait_ms) > 0;
}

// connect() to the socket: 0 accepted, else errno (ENOENT before bind, ECONNREFUSED between bind
// and listen).
int TryConnect(const std::filesystem::path& socket_path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return errno;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, socket_path.c_str(), sizeof(address.sun_path) - 1);
  const int result = ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0 ? 0 : errno;
  ::close(fd);
  return result;
}

std::filesystem::path MakeFolder() {
  // A unix socket path must fit sun_path (108 bytes): prefer $TMPDIR, fall back to /tmp.
  std::filesystem::path base = std::filesystem::temp_directory_path();
  if (base.string().size() > 60) base = "/tmp";
  std::string pattern = (base / "facecap-pulse-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) throw IoError("cannot create a folder under " + base.string() + ": " + std::strerror(errno));
  return pattern;
}

}  // namespace

void PrivatePulseServerOptions::Check() const {
  const char* owner = "PrivatePulseServerOptions";
  const bool name_ok = !sink_name.empty() && sink_name.find_first_of(" \t\n'\"=/") == std::string::npos;
  CheckOption(name_ok, owner, "sink_name", sink_name, "must be a non-empty name without spaces, quotes, '=' or '/'");
  CheckOption(rate_hz >= 1000 && rate_hz <= 384000, owner, "rate_hz", rate_hz, "must be in [1000, 384000]");
  CheckOption(channels >= 1 && channels <= 32, owner, "channels", channels, "must be in [1, 32]");
  CheckOption(!program.empty(), owner, "program", program, "must name the pulseaudio program");
  CheckOption(start_timeout.count() >= 1, owner, "start_timeout", start_timeout.count(), "must be >= 1 ms");
}

PrivatePulseServer::PrivatePulseServer(PrivatePulseServerOptions options) : options_(std::move(options)) {
  options_.Check();
  folder_ = MakeFolder();
  server_ = "unix:" + (folder_ / "native").string();
  try {
    // Watch before spawning, so the socket's creation cannot be missed.
    inotify_ = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
    if (inotify_ < 0 || ::inotify_add_watch(inotify_, folder_.c_str(), IN_CREATE | IN_MOVED_TO) < 0)
      throw IoError(std::string("inotify on ") + folder_.string() + ": " + std::strerror(errno));
    Spawn();
    WaitUntilReady();
  } catch (...) {
    Kill();
    if (inotify_ >= 0) ::close(inotify_);
    std::error_code ignored;
    std::filesystem::remove_all(folder_, ignored);
    throw;
  }
}

PrivatePulseServer::~PrivatePulseServer() {
  Kill();
  if (inotify_ >= 0) ::close(inotify_);
  std::error_code ignored;
  std::filesystem::remove_all(folder_, ignored);
}

void PrivatePulseServer::Spawn() {
  const std::string spec = " rate=" + std::to_string(options_.rate_hz) + " channels=" + std::to_string(options_.channels) +
                           " format=float32le";
  const std::string silence = options_.sink_name + "-silence";
  // Why each line (all measured with PulseAudio 16.1):
  // - norewinds=1: a starting stream is otherwise mixed in by rewinding the sink, and the monitor,
  //   which has already passed on what the sink rendered ahead, then misses the stream's first
  //   milliseconds. Without rewinds the stream starts after that (≤ 3.3 ms) and arrives whole.
  // - An idle null sink renders 2-second blocks (its maximum latency), so a client arriving then
  //   waits up to 2 s for its first data. The loopback from a silent null source is a permanent
  //   low-latency stream (configured latency 3.3 ms) that keeps the sink rendering small blocks;
  //   it plays silence, so what is played into the sink reaches the monitor unchanged.
  // - The suspend/resume restarts the sink's clock, ending the 2-second block it rendered when it
  //   was created, before any client can connect.
  // - auth-anonymous: the daemon's cookie would live in its private folder, where clients do not
  //   look. The native protocol loads last: once its socket accepts, everything above exists.
  // --exit-idle-time=10 rather than never: this object holds a connection (lifeline_) for as long
  // as it lives, so the daemon is never idle before the destructor kills it; if this process dies
  // without running it, the connection drops and the daemon exits by itself instead of lingering.
  std::ofstream script(folder_ / "startup.pa");
  script << "load-module module-null-sink sink_name=" << options_.sink_name << spec << " norewinds=1\n"
         << "load-module module-null-source source_name=" << silence << spec << "\n"
         << "load-module module-loopback source=" << silence << " sink=" << options_.sink_name << " latency_msec=10\n"
         << "suspend-sink " << options_.sink_name << " 1\n"
         << "suspend-sink " << options_.sink_name << " 0\n"
         << "load-module module-native-protocol-unix socket=" << (folder_ / "native").string() << " auth-anonymous=1\n";
  script.close();
  if (!script) throw IoError("cannot write " + (folder_ / "startup.pa").string());
  // -n -F startup.pa: no default.pa, only the modules above (so no stream-restore changing
  // volumes, no suspend-on-idle stopping the sink). No realtime/high priority: they ask rtkit
  // over D-Bus.
  std::vector<std::string> args = {options_.program, "-n", "-F", (folder_ / "startup.pa").string(), "--daemonize=no",
                                   "--system=no", "--exit-idle-time=10", "--disable-shm=yes", "--use-pid-file=no",
                                   "--realtime=no", "--high-priority=no", "--no-cpu-limit=yes", "--log-target=stderr"};
  const std::string folder = folder_.string();
  std::vector<std::string> env = {"HOME=" + folder, "XDG_RUNTIME_DIR=" + folder, "PULSE_RUNTIME_PATH=" + folder,
                                  "PULSE_STATE_PATH=" + folder + "/state", "XDG_CONFIG_HOME=" + folder + "/config",
                                  "LC_ALL=C"};
  if (const char* path = std::getenv("PATH")) env.push_back(std::string("PATH=") + path);
  std::vector<char*> argv, envp;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);

  const std::string log = (folder_ / "daemon.log").string();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  // Descriptors of this process (other tests' sockets, …) must not leak into the daemon.
  posix_spawn_file_actions_addclosefrom_np(&actions, 3);
  const int spawned = options_.program.find('/') == std::string::npos
                          ? ::posix_spawnp(&pid_, argv[0], &actions, nullptr, argv.data(), envp.data())
                          : ::posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    pid_ = -1;
    throw IoError("cannot start " + options_.program + " (" + std::strerror(spawned) +
                  "): install pulseaudio (Debian package pulseaudio) or set PrivatePulseServerOptions::program");
  }
  // The raw syscall: glibc 2.36's <sys/pidfd.h> lacks extern "C", so its wrapper does not link from C++.
  pidfd_ = static_cast<int>(::syscall(SYS_pidfd_open, pid_, 0));
  if (pidfd_ < 0) Fail(std::string("pidfd_open: ") + std::strerror(errno));
}

void PrivatePulseServer::WaitUntilReady() {
  const auto deadline = Clock::now() + options_.start_timeout;
  const std::filesystem::path socket_path = folder_ / "native";
  while (true) {
    const int result = TryConnect(socket_path);
    if (result == 0) break;
    if (Exited(pidfd_, 0)) Fail("exited while starting");
    if (Clock::now() >= deadline)
      Fail("did not accept connections on " + socket_path.string() + " within " +
           std::to_string(options_.start_timeout.count()) + " ms");
    if (result == ECONNREFUSED) {
      // Bound but not yet listening: a window of microseconds with no event to wait for, so the
      // daemon's exit is polled for a millisecond before trying again.
      Exited(pidfd_, 1);
      continue;
    }
    // Not there yet: wait for something to appear in the folder, or for the daemon to die.
    pollfd fds[2] = {{inotify_, POLLIN, 0}, {pidfd_, POLLIN, 0}};
    ::poll(fds, 2, MillisecondsLeft(deadline));
    char events[4096];
    while (::read(inotify_, events, sizeof(events)) > 0) {
    }
  }
  // The socket accepts; the protocol handshake completes only once startup has finished, so this
  // waits for the daemon to be serving. That connection stays open as the lifeline (see Spawn).
  std::string error;
  lifeline_loop_ = std::make_unique<pulse::Loop>();
  lifeline_ = std::make_unique<pulse::Context>(*lifeline_loop_);
  if (!lifeline_->Connect(server_, deadline, &error)) Fail(error);
  // And the sink really was created.
  AudioListOptions list;
  list.server = server_;
  list.timeout = std::chrono::milliseconds(std::max(MillisecondsLeft(deadline), 1));
  const auto sinks = ListAudioSinks(&error, list);
  const bool has_sink = std::any_of(sinks.begin(), sinks.end(), [&](const AudioDeviceInfo& s) { return s.name == options_.sink_name; });
  if (!has_sink) Fail(error.empty() ? "serves no sink named " + options_.sink_name : error);
}

void PrivatePulseServer::Fail(const std::string& what) {
  Kill();
  std::string log = Log();
  if (log.size() > 2000) log = "…" + log.substr(log.size() - 2000);
  throw IoError("private PulseAudio server in " + folder_.string() + " " + what +
                (log.empty() ? std::string() : "; its log:\n" + log));
}

void PrivatePulseServer::Kill() {
  lifeline_.reset();
  lifeline_loop_.reset();
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  if (pidfd_ < 0 || !Exited(pidfd_, 3000)) ::kill(pid_, SIGKILL);
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (pidfd_ >= 0) ::close(pidfd_);
  pidfd_ = -1;
}

void PrivatePulseServer::SetSuspended(bool suspended) {
  pulse::Loop loop;
  pulse::Context context(loop);
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  std::string error;
  if (!context.Connect(server_, deadline, &error)) throw IoError(error);
  bool ok = false;
  pa_operation* operation = pa_context_suspend_sink_by_name(
      context.get(), options_.sink_name.c_str(), suspended ? 1 : 0,
      [](pa_context*, int success, void* user) { *static_cast<bool*>(user) = success != 0; }, &ok);
  if (!pulse::Await(loop, operation, deadline) || !ok)
    throw IoError("PulseAudio server " + server_ + " did not " + (suspended ? "suspend" : "resume") + " sink " +
                  options_.sink_name + ": " + context.LastError());
}

std::string PrivatePulseServer::Log() const {
  std::ifstream in(folder_ / "daemon.log");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace facecap::acq

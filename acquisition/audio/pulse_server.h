#pragma once
// A private, user-level PulseAudio daemon with one null sink, for tests and the demo: a real audio
// path (the sink's monitor records exactly what is played into it) on a machine without sound
// hardware or a desktop session, and without touching the user's own sound server.
//
// Each server lives in a temporary folder of its own (runtime, state and config paths, the
// native-protocol socket, the daemon's log), so any number can run side by side, one per test.
// Clients must be pointed at server() explicitly (AudioSourceOptions::server, …); nothing is put
// in this process's environment.
//
// Besides the sink, the server holds a silent null source "<sink_name>-silence" looped into the
// sink: a permanent low-latency stream that keeps the sink rendering 3.3-ms blocks, so clients get
// data at once (an idle null sink renders 2-second blocks). The sink does not rewind, so a stream
// that starts reaches the monitor from its first sample. pulse_server.cpp says why in detail.
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>

namespace facecap::acq {

namespace pulse {
class Loop;
class Context;
}  // namespace pulse

struct PrivatePulseServerOptions {
  std::string sink_name = "fcsink";  // the null sink; its monitor is "<sink_name>.monitor"
  int rate_hz = 48000;               // the sink's rate (float32le, so nothing is converted)
  int channels = 2;
  std::string program = "pulseaudio";  // the daemon, looked up in PATH unless it has a '/'
  std::chrono::milliseconds start_timeout{10000};  // until the socket accepts and the sink exists
  void Check() const;  // throws OptionsError naming the field and rule
};

class PrivatePulseServer {
 public:
  // Starts the daemon and waits (for events, within start_timeout) until its socket accepts and
  // the null sink is listed. Throws IoError with the daemon's log when it cannot start.
  explicit PrivatePulseServer(PrivatePulseServerOptions options = {});
  // Kills and reaps the daemon and removes the folder. Should this process die without it (a
  // crash, a test runner's SIGKILL), the daemon loses its last client and exits 10 s later.
  ~PrivatePulseServer();
  PrivatePulseServer(const PrivatePulseServer&) = delete;
  PrivatePulseServer& operator=(const PrivatePulseServer&) = delete;

  // "unix:<folder>/native", for AudioSourceOptions::server and friends.
  const std::string& server() const { return server_; }
  const std::string& sink_name() const { return options_.sink_name; }
  std::string monitor_name() const { return options_.sink_name + ".monitor"; }
  std::string sink_url() const { return "pulse://" + sink_name(); }
  std::string monitor_url() const { return "pulse://" + monitor_name(); }
  const std::filesystem::path& folder() const { return folder_; }
  pid_t pid() const { return pid_; }
  // Stops the daemon now (SIGTERM, then SIGKILL after 3 s) and reaps it; idempotent. Clients see
  // the server go away. The folder stays until destruction.
  void Kill();
  // Suspends or resumes the null sink (and with it its monitor), like a device that stops
  // delivering audio for a while. Throws IoError when the server does not do it within 5 s.
  void SetSuspended(bool suspended);
  // What the daemon has written to its log so far.
  std::string Log() const;

 private:
  void Spawn();
  void WaitUntilReady();
  [[noreturn]] void Fail(const std::string& what);

  PrivatePulseServerOptions options_;
  std::filesystem::path folder_;
  std::string server_;
  pid_t pid_ = -1;
  int pidfd_ = -1;    // becomes readable when the daemon exits
  int inotify_ = -1;  // watches the folder for the socket
  // A connection held for the server's lifetime: while it is open the daemon is never idle.
  std::unique_ptr<pulse::Loop> lifeline_loop_;
  std::unique_ptr<pulse::Context> lifeline_;
};

}  // namespace facecap::acq

#pragma once
// Internal to acquisition/audio: a libpulse event loop and context with bounded waits, shared by
// the record source, the playback sink and the device lists. Each owner runs its loop on one
// thread; only Wakeup() may be called from another.
//
// Why not pa_simple or pa_threaded_mainloop: pa_simple_read/new block without a timeout (a stalled
// or unreachable server would hang the caller), and the threaded loop's wait has no timeout either.
// A plain pa_mainloop iterated with an explicit poll timeout gives every wait a deadline.
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <pulse/pulseaudio.h>

namespace facecap::acq::pulse {

using Clock = std::chrono::steady_clock;

// CLOCK_MONOTONIC nanoseconds (steady_clock is CLOCK_MONOTONIC on Linux).
std::int64_t NowNs();

// "PulseAudio server unix:/…/native", or "the default PulseAudio server" when `server` is empty
// (libpulse then looks at $PULSE_SERVER, client.conf and the user's runtime folder).
std::string DescribeServer(const std::string& server);

class Loop {
 public:
  Loop();
  ~Loop();
  Loop(const Loop&) = delete;
  Loop& operator=(const Loop&) = delete;

  pa_mainloop_api* api() { return pa_mainloop_get_api(loop_); }
  // Waits for events at most `max_wait` (0 = only what is ready) and dispatches them.
  // Returns false when the loop failed (poll error).
  bool Iterate(std::chrono::microseconds max_wait);
  // Iterates until `done()` is true or `deadline` passes; returns done(). `interrupted` (may be
  // empty) is checked between iterations and ends the wait early.
  bool RunUntil(const std::function<bool()>& done, Clock::time_point deadline,
                const std::function<bool()>& interrupted = {});
  // Thread-safe: makes a blocked Iterate() return.
  void Wakeup() { pa_mainloop_wakeup(loop_); }

 private:
  pa_mainloop* loop_;
};

// A connected context. Connect() never autospawns a daemon (an explicit server, or libpulse's
// lookup of an existing one) and never waits past the deadline.
class Context {
 public:
  explicit Context(Loop& loop);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // True when ready; otherwise false with `error` naming the server and the reason.
  bool Connect(const std::string& server, Clock::time_point deadline, std::string* error,
               const std::function<bool()>& interrupted = {});
  pa_context* get() { return context_; }
  bool good() const;  // still connected
  std::string LastError() const;  // libpulse's text for the context's last error

 private:
  Loop& loop_;
  pa_context* context_ = nullptr;
};

// Runs an operation to completion (or the deadline); unrefs it. Returns whether it completed.
bool Await(Loop& loop, pa_operation* operation, Clock::time_point deadline);

// float32 native-endian sample spec and a default channel map for `channels`.
pa_sample_spec FloatSpec(int rate_hz, int channels);
pa_channel_map DefaultChannelMap(int channels);
std::vector<std::string> ChannelNames(const pa_channel_map& map);

}  // namespace facecap::acq::pulse

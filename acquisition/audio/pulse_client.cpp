#include "acquisition/audio/pulse_client.h"

#include <algorithm>
#include <cstdlib>

#include "core/error.h"

namespace facecap::acq::pulse {

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

std::string DescribeServer(const std::string& server) {
  if (!server.empty()) return "PulseAudio server " + server;
  if (const char* env = std::getenv("PULSE_SERVER"); env && *env)
    return "PulseAudio server " + std::string(env) + " (from $PULSE_SERVER)";
  return "the default PulseAudio server";
}

Loop::Loop() : loop_(pa_mainloop_new()) {
  if (!loop_) throw Error("libpulse: cannot create a main loop (out of memory?)");
}

Loop::~Loop() { pa_mainloop_free(loop_); }

bool Loop::Iterate(std::chrono::microseconds max_wait) {
  // The timeout argument is an int of microseconds; cap it so it never overflows.
  const int timeout_us = static_cast<int>(std::clamp<std::int64_t>(max_wait.count(), 0, 1'000'000));
  if (pa_mainloop_prepare(loop_, timeout_us) < 0) return false;
  if (pa_mainloop_poll(loop_) < 0) return false;
  return pa_mainloop_dispatch(loop_) >= 0;
}

bool Loop::RunUntil(const std::function<bool()>& done, Clock::time_point deadline,
                    const std::function<bool()>& interrupted) {
  while (!done()) {
    if (interrupted && interrupted()) return false;
    const auto now = Clock::now();
    if (now >= deadline) return false;
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now);
    if (!Iterate(std::min(left, std::chrono::microseconds(100'000)))) return done();
  }
  return true;
}

Context::Context(Loop& loop) : loop_(loop) {
  pa_proplist* props = pa_proplist_new();
  pa_proplist_sets(props, PA_PROP_APPLICATION_NAME, "facecap");
  pa_proplist_sets(props, PA_PROP_APPLICATION_ID, "se.facecap");
  context_ = pa_context_new_with_proplist(loop_.api(), "facecap", props);
  pa_proplist_free(props);
  if (!context_) throw Error("libpulse: cannot create a context (out of memory?)");
}

Context::~Context() {
  pa_context_set_state_callback(context_, nullptr, nullptr);
  pa_context_disconnect(context_);
  pa_context_unref(context_);
}

bool Context::good() const { return PA_CONTEXT_IS_GOOD(pa_context_get_state(context_)); }

std::string Context::LastError() const { return pa_strerror(pa_context_errno(context_)); }

bool Context::Connect(const std::string& server, Clock::time_point deadline, std::string* error,
                      const std::function<bool()>& interrupted) {
  const std::string who = DescribeServer(server);
  // NOAUTOSPAWN: facecap never starts a daemon behind the user's back; a missing server is an error.
  if (pa_context_connect(context_, server.empty() ? nullptr : server.c_str(), PA_CONTEXT_NOAUTOSPAWN, nullptr) < 0) {
    if (error) *error = "cannot reach " + who + ": " + LastError();
    return false;
  }
  const bool settled = loop_.RunUntil(
      [&] {
        const pa_context_state_t state = pa_context_get_state(context_);
        return state == PA_CONTEXT_READY || !PA_CONTEXT_IS_GOOD(state);
      },
      deadline, interrupted);
  if (settled && pa_context_get_state(context_) == PA_CONTEXT_READY) return true;
  if (error) {
    if (!settled)
      *error = who + " did not answer in time (is it running and reachable?)";
    else
      *error = "cannot reach " + who + ": " + LastError() +
               (server.empty() ? " (no PulseAudio daemon runs for this user, or name a server explicitly)" : "");
  }
  return false;
}

bool Await(Loop& loop, pa_operation* operation, Clock::time_point deadline) {
  if (!operation) return false;
  const bool done = loop.RunUntil([&] { return pa_operation_get_state(operation) != PA_OPERATION_RUNNING; }, deadline);
  if (!done) pa_operation_cancel(operation);
  const bool ok = pa_operation_get_state(operation) == PA_OPERATION_DONE;
  pa_operation_unref(operation);
  return ok;
}

pa_sample_spec FloatSpec(int rate_hz, int channels) {
  pa_sample_spec spec{};
  spec.format = PA_SAMPLE_FLOAT32NE;
  spec.rate = static_cast<std::uint32_t>(rate_hz);
  spec.channels = static_cast<std::uint8_t>(channels);
  return spec;
}

pa_channel_map DefaultChannelMap(int channels) {
  pa_channel_map map;
  // PA_CHANNEL_MAP_DEFAULT is defined for 1–8 channels; beyond that every channel is "aux".
  if (!pa_channel_map_init_auto(&map, static_cast<unsigned>(channels), PA_CHANNEL_MAP_DEFAULT))
    pa_channel_map_init_extend(&map, static_cast<unsigned>(channels), PA_CHANNEL_MAP_AUX);
  return map;
}

std::vector<std::string> ChannelNames(const pa_channel_map& map) {
  std::vector<std::string> names;
  for (unsigned c = 0; c < map.channels; ++c) names.emplace_back(pa_channel_position_to_string(map.map[c]));
  return names;
}

}  // namespace facecap::acq::pulse

#pragma once
// What the QTM client's tests share: a small take, client and tracker options for fast tests,
// waiting for a condition, collecting one capture, and capturing the log.
#include <algorithm>
#include <chrono>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/sinks/ostream_sink.h>

#include "acquisition/qtm/qtm_client.h"
#include "acquisition/qtm/tracker_server.h"
#include "core/log.h"
#include "tests/acquisition/fake_qtm_server.h"
#include "tests/test_support.h"

namespace facecap::acq::qtm {

using namespace std::chrono_literals;

inline core::Take MakeTake(std::int64_t frames, double rate_hz, std::uint64_t salt) {
  core::Take take({"LEar", "REar", "8.1", "8.2"}, frames, rate_hz);
  auto rng = test::Rng(salt);
  std::uniform_real_distribution<float> coord(-300, 300);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < 4; ++m) {
      if (m == 3 && f % 7 == 2) continue;
      take.Position(f, m) = Eigen::Vector3f(coord(rng), coord(rng), coord(rng));
      take.residuals(f, m) = 0.3f;
      take.flags(f, m) = core::kMeasured;
    }
  core::AnalogChannel sync{"sync", "V", "", 2 * rate_hz, {}, 1.0, 0.0};
  for (std::int64_t s = 0; s < 2 * frames; ++s) sync.samples.push_back(static_cast<float>(s % 5));
  take.analog.push_back(sync);
  return take;
}

inline QtmClientOptions ClientOptions(std::uint16_t port) {
  QtmClientOptions options;
  options.port = port;
  options.initial_backoff = 50ms;
  options.max_backoff = 200ms;
  options.command_timeout = 1000ms;
  return options;
}

inline EmulatedTrackerOptions TrackerOptions(TrackerFaults faults = {}) {
  EmulatedTrackerOptions options;
  options.port = 0;
  options.autostart = false;
  options.faults = faults;
  return options;
}

template <typename Pred>
inline bool WaitFor(Pred pred, std::chrono::milliseconds timeout = 5000ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

inline bool HasEvent(const std::vector<SourceEvent>& events, SourceEvent::Kind kind) {
  for (const auto& e : events)
    if (e.kind == kind) return true;
  return false;
}

// Collects frames until CaptureStopped arrives (or the timeout), keeping the events.
inline std::vector<Frame> CollectCapture(QtmClient& client, std::vector<SourceEvent>& events, std::chrono::milliseconds timeout) {
  std::vector<Frame> frames;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto frame = client.NextFrame(20ms)) frames.push_back(std::move(*frame));
    for (auto& e : client.TakeEvents()) events.push_back(e);
    if (HasEvent(events, SourceEvent::Kind::kCaptureStopped)) {
      while (auto frame = client.NextFrame(50ms)) frames.push_back(std::move(*frame));
      break;
    }
  }
  return frames;
}

using test::FakeServer;

class CapturedLog {
 public:
  CapturedLog() : sink_(std::make_shared<spdlog::sinks::ostream_sink_mt>(stream_)) { Log().sinks().push_back(sink_); }
  ~CapturedLog() {
    auto& sinks = Log().sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  std::string text() {
    Log().flush();
    return stream_.str();
  }

 private:
  std::ostringstream stream_;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink_;
};

}  // namespace facecap::acq::qtm

#include "acquisition/replay/replay_source.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "core/error.h"
#include "core/io/registry.h"
#include "core/log.h"
#include "core/options.h"

namespace facecap::acq {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t NowNs() {
  // steady_clock is CLOCK_MONOTONIC on Linux, the clock Frame::received_ns promises.
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

std::int64_t FloorSamples(std::int64_t row, double analog_rate_hz, double rate_hz) {
  // The epsilon keeps integer ratios (1000 Hz analog at 100 Hz) from flooring 9.9999 to 9.
  return static_cast<std::int64_t>(std::floor(static_cast<double>(row) * analog_rate_hz / rate_hz + 1e-9));
}

}  // namespace

void ReplaySourceOptions::Check() const {
  const char* owner = "ReplaySourceOptions";
  CheckOption(speed >= 0.0 && std::isfinite(speed), owner, "speed", speed, "must be >= 0 (0 = as fast as possible)");
  CheckOption(queue_capacity >= 1, owner, "queue_capacity", queue_capacity, "must be >= 1");
}

ReplaySourceOptions ParseReplayUrl(const std::string& url) {
  const std::string_view scheme = "replay://";
  if (std::string_view(url).substr(0, scheme.size()) != scheme)
    throw OptionsError("replay URL '" + url + "' must start with replay://, e.g. replay://take.c3d?speed=2");
  std::string rest = url.substr(scheme.size());
  ReplaySourceOptions options;
  const std::size_t question = rest.rfind('?');
  if (question != std::string::npos) {
    std::string_view query = std::string_view(rest).substr(question + 1);
    while (!query.empty()) {
      const std::size_t amp = query.find('&');
      const std::string_view item = query.substr(0, amp);
      query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
      const std::size_t eq = item.find('=');
      const std::string_view key = item.substr(0, eq);
      const std::string_view value = eq == std::string_view::npos ? std::string_view() : item.substr(eq + 1);
      if (key == "speed") {
        const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), options.speed);
        if (value.empty() || ec != std::errc() || end != value.data() + value.size())
          throw OptionsError("replay URL '" + url + "': speed '" + std::string(value) + "' is not a number");
      } else if (key == "loop") {
        if (value == "1" || value == "true" || value.empty())
          options.loop = true;
        else if (value == "0" || value == "false")
          options.loop = false;
        else
          throw OptionsError("replay URL '" + url + "': loop must be 0 or 1");
      } else {
        throw OptionsError("replay URL '" + url + "': unknown parameter '" + std::string(key) + "' (known: speed, loop)");
      }
    }
    rest.resize(question);
  }
  if (rest.empty()) throw OptionsError("replay URL '" + url + "' names no file, e.g. replay://take.c3d");
  options.file = rest;
  options.Check();
  return options;
}

ReplaySource::ReplaySource(ReplaySourceOptions options)
    : options_((options.Check(), std::move(options))), channel_(options_.queue_capacity, SourceChannel::WhenFull::kWait) {}

ReplaySource::ReplaySource(core::Take take, ReplaySourceOptions options)
    : options_((options.Check(), std::move(options))),
      take_(std::move(take)),
      have_take_(true),
      channel_(options_.queue_capacity, SourceChannel::WhenFull::kWait) {}

ReplaySource::~ReplaySource() { Stop(); }

void ReplaySource::PrepareTake() {
  if (!(take_.rate_hz > 0.0) || !std::isfinite(take_.rate_hz))
    throw Error(options_.file.string() + " has no frame rate; replay needs one to pace and timestamp frames");
  description_ = {};
  description_.rate_hz = take_.rate_hz;
  description_.marker_names = take_.marker_names;
  analog_groups_.clear();
  for (int c = 0; c < static_cast<int>(take_.analog.size()); ++c) {
    const core::AnalogChannel& channel = take_.analog[static_cast<std::size_t>(c)];
    auto group = std::find_if(analog_groups_.begin(), analog_groups_.end(),
                              [&](const AnalogGroup& g) { return g.rate_hz == channel.rate_hz; });
    if (group == analog_groups_.end()) group = analog_groups_.insert(analog_groups_.end(), AnalogGroup{channel.rate_hz, {}});
    group->channels.push_back(c);
    description_.analog.push_back({channel.name, channel.unit, channel.rate_hz,
                                   static_cast<std::uint32_t>(group - analog_groups_.begin())});
  }
}

void ReplaySource::Start() {
  if (thread_.joinable()) return;
  SetState(SourceState::kConnecting, "reading " + options_.file.string());
  try {
    if (!have_take_) {
      take_ = io::ReadTake(options_.file);
      have_take_ = true;
    }
    PrepareTake();
  } catch (const Error& error) {
    SetState(SourceState::kDisconnected, error.what());
    throw;
  }
  channel_.Open();
  thread_ = std::thread([this] { Run(); });
}

void ReplaySource::Stop() {
  if (!thread_.joinable()) return;
  channel_.Close();  // wakes the player wherever it waits, and every consumer
  thread_.join();
  // An error state keeps its message; a playback cut short is "finished: stopped".
  channel_.UpdateStatus([](SourceStatus& status) {
    if (status.state == SourceState::kStreaming || status.state == SourceState::kConnecting) {
      status.state = SourceState::kFinished;
      status.message = "stopped";
      ++status.status_sequence;
    }
  });
}

std::optional<Frame> ReplaySource::NextFrame(std::chrono::milliseconds timeout) { return channel_.NextFrame(timeout); }

std::vector<SourceEvent> ReplaySource::TakeEvents() { return channel_.TakeEvents(); }

SourceStatus ReplaySource::status() const {
  SourceStatus status = channel_.status();
  std::lock_guard lock(mutex_);
  const std::int64_t since = NowNs() - 1'000'000'000;
  status.rate_hz = static_cast<double>(std::count_if(emitted_ns_.begin(), emitted_ns_.end(),
                                                     [&](std::int64_t t) { return t >= since; }));
  return status;
}

StreamDescription ReplaySource::description() const {
  std::lock_guard lock(mutex_);
  return description_;
}

void ReplaySource::SetState(SourceState state, const std::string& message) { channel_.SetState(state, message); }

Frame ReplaySource::MakeFrame(std::int64_t index) const {
  const std::int64_t frames = take_.frame_count();
  const std::int64_t row = index % frames, loop = index / frames;
  const int markers = take_.marker_count();
  Frame frame;
  frame.frame_number = static_cast<std::uint32_t>(take_.first_frame + index);
  frame.timestamp_us = std::llround(static_cast<double>(index) * 1e6 / take_.rate_hz);
  const auto positions = take_.positions.row(row);
  frame.positions.assign(positions.data(), positions.data() + positions.size());
  if (take_.residuals.rows() == frames && take_.residuals.cols() == markers) {
    const auto residuals = take_.residuals.row(row);
    frame.residuals.assign(residuals.data(), residuals.data() + residuals.size());
  } else {
    frame.residuals.assign(static_cast<std::size_t>(markers), -1.0f);
  }
  for (std::size_t g = 0; g < analog_groups_.size(); ++g) {
    const AnalogGroup& group = analog_groups_[g];
    // Channels of one rate may still differ in length (a truncated file): use the shortest.
    std::int64_t length = INT64_MAX;
    for (const int c : group.channels)
      length = std::min<std::int64_t>(length, static_cast<std::int64_t>(take_.analog[static_cast<std::size_t>(c)].samples.size()));
    const std::int64_t begin = std::min(FloorSamples(row, group.rate_hz, take_.rate_hz), length);
    const std::int64_t end = std::min(FloorSamples(row + 1, group.rate_hz, take_.rate_hz), length);
    AnalogBlock block;
    block.device_id = static_cast<std::uint32_t>(g);
    block.first_sample = static_cast<std::uint32_t>(loop * length + begin);
    block.channel_count = static_cast<std::uint32_t>(group.channels.size());
    block.samples_per_channel = static_cast<std::uint32_t>(end - begin);
    for (const int c : group.channels) {
      const std::vector<float>& samples = take_.analog[static_cast<std::size_t>(c)].samples;
      block.samples.insert(block.samples.end(), samples.begin() + begin, samples.begin() + end);
    }
    frame.analog.push_back(std::move(block));
  }
  return frame;
}

void ReplaySource::Run() {
  // The thread boundary: nothing may escape, so an unexpected failure becomes status.
  try {
    const std::int64_t frames = take_.frame_count();
    std::multimap<std::int64_t, std::string> events_by_row;
    for (const core::Event& event : take_.events)
      events_by_row.emplace(static_cast<std::int64_t>(std::floor(event.time_s * take_.rate_hz + 1e-9)), event.name);
    const auto start = Clock::now();
    const double frames_per_second = take_.rate_hz * options_.speed;
    for (std::int64_t index = 0; frames > 0 && (options_.loop || index < frames); ++index) {
      const auto due = start + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(options_.speed > 0 ? index / frames_per_second : 0.0));
      if (options_.speed > 0 && !channel_.SleepUntil(due)) return;
      Frame frame = MakeFrame(index);
      const std::int64_t now = NowNs();
      frame.received_ns = now;
      const auto [first, last] = events_by_row.equal_range(index % frames);
      for (auto it = first; it != last; ++it) channel_.PushEvent(SourceEvent::Kind::kOther, it->second, now);
      // Back-pressure instead of dropping (the channel waits for room): a replay has all the time
      // in the world.
      const bool queued = channel_.Push(std::move(frame), [&](SourceStatus& status) {
        ++status.frames_received;
        // Lateness against the schedule: how far the player is behind real time.
        status.latency_ms = options_.speed > 0 ? std::chrono::duration<double, std::milli>(Clock::now() - due).count() : 0.0;
        if (status.state != SourceState::kStreaming) {
          status.state = SourceState::kStreaming;
          status.message = "replaying " + options_.file.string();
          ++status.status_sequence;
        }
      });
      if (!queued) return;  // stopped
      std::lock_guard lock(mutex_);
      emitted_ns_.push_back(now);
      while (!emitted_ns_.empty() && emitted_ns_.front() < now - 1'000'000'000) emitted_ns_.pop_front();
    }
    SetState(SourceState::kFinished, "end of file " + options_.file.string() + " (" + std::to_string(frames) + " frames)");
  } catch (const std::exception& error) {
    SetState(SourceState::kDisconnected, std::string("replay stopped: ") + error.what());
  } catch (...) {
    SetState(SourceState::kDisconnected, "replay stopped: unknown error");
  }
}

}  // namespace facecap::acq

#include "acquisition/audio/pulse_source.h"

#include <algorithm>
#include <cmath>

#include "acquisition/audio/audio_devices.h"
#include "acquisition/audio/pulse_client.h"

namespace facecap::acq {
namespace {

constexpr std::int64_t kClockWindowNs = 2'000'000'000;  // the clock model's memory (see header)
constexpr std::int64_t kShiftWindowNs = 250'000'000;    // a shift must persist this long …
constexpr double kShiftNs = 50e6;                         // … and be this large to re-anchor
constexpr int kServerBufferMs = 2000;                     // PulseAudio's record buffer for us

// Sliding-window minimum: the front holds the smallest value measured within `span_ns`.
void PushMinimum(std::deque<std::pair<std::int64_t, double>>& window, std::int64_t now_ns, double value,
                 std::int64_t span_ns) {
  while (!window.empty() && window.back().second >= value) window.pop_back();
  window.emplace_back(now_ns, value);
  while (window.front().first < now_ns - span_ns) window.pop_front();
}

}  // namespace

PulseAudioSource::PulseAudioSource(std::string source, AudioSourceOptions options)
    : source_(std::move(source)), options_(std::move(options)) {
  options_.Check();
  format_.rate_hz = options_.rate_hz;
  format_.channels = options_.channels;
  format_.channel_names = pulse::ChannelNames(pulse::DefaultChannelMap(options_.channels));
  block_frames_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(options_.rate_hz) * options_.fragment_ms / 1000);
  queue_capacity_ = static_cast<std::size_t>(std::max(1, options_.queue_ms / options_.fragment_ms));
  loop_ = std::make_unique<pulse::Loop>();
}

PulseAudioSource::~PulseAudioSource() { Stop(); }

std::string PulseAudioSource::SourceLabel() const {
  return source_.empty() ? std::string("the default source") : "source '" + source_ + "'";
}

std::string PulseAudioSource::StreamingMessage() const {
  return "recording " + SourceLabel() + " on " + pulse::DescribeServer(options_.server);
}

void PulseAudioSource::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  SetState(AudioState::kConnecting, "connecting to " + pulse::DescribeServer(options_.server));
  thread_ = std::thread([this] { Run(); });
}

void PulseAudioSource::Stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  loop_->Wakeup();
  stop_requested_.notify_all();
  thread_.join();
  std::lock_guard lock(mutex_);
  // As in ReplaySource: an error state keeps its message; a stream cut short is "finished: stopped".
  if (status_.state != AudioState::kDisconnected) {
    status_.state = AudioState::kFinished;
    status_.message = "stopped";
    ++status_.status_sequence;
  }
  block_ready_.notify_all();
}

std::optional<AudioBlock> PulseAudioSource::NextBlock(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  block_ready_.wait_for(lock, timeout, [&] { return !queue_.empty() || stop_.load(); });
  if (queue_.empty()) return std::nullopt;
  AudioBlock block = std::move(queue_.front());
  queue_.pop_front();
  return block;
}

AudioStatus PulseAudioSource::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

void PulseAudioSource::SetState(AudioState state, const std::string& message) {
  std::lock_guard lock(mutex_);
  if (status_.state == state && status_.message == message) return;
  status_.state = state;
  status_.message = message;
  ++status_.status_sequence;
}

void PulseAudioSource::Run() {
  // Everything libpulse does happens here; nothing escapes the thread (errors become status).
  auto backoff = std::chrono::milliseconds(250);
  while (!Stopping()) {
    std::string error;
    // Once the clock model exists, a connection is a reconnection: the next data skips the gap.
    // (Set before connecting: data can arrive while the stream is still being opened.)
    gap_pending_ = have_clock_;
    try {
      pulse::Context context(*loop_);
      const auto deadline = pulse::Clock::now() + std::chrono::milliseconds(options_.connect_timeout_ms);
      if (context.Connect(options_.server, deadline, &error, [this] { return Stopping(); }) && OpenStream(context, &error)) {
        backoff = std::chrono::milliseconds(250);
        SetState(AudioState::kStreaming, StreamingMessage());
        StreamUntilFailure(context, &error);
      }
      CloseStream();
    } catch (const std::exception& e) {
      CloseStream();
      error = e.what();
    }
    FlushPending();
    if (Stopping()) break;
    if (error.empty()) error = "PulseAudio stream ended";
    SetState(AudioState::kDisconnected, error + " (retrying)");
    std::unique_lock lock(mutex_);
    stop_requested_.wait_for(lock, backoff, [&] { return stop_.load(); });
    backoff = std::min(backoff * 2, std::chrono::milliseconds(options_.reconnect_max_ms));
  }
  FlushPending();
}

bool PulseAudioSource::OpenStream(pulse::Context& context, std::string* error) {
  const pa_sample_spec spec = pulse::FloatSpec(options_.rate_hz, options_.channels);
  const pa_channel_map map = pulse::DefaultChannelMap(options_.channels);
  stream_ = pa_stream_new(context.get(), "facecap capture", &spec, &map);
  if (!stream_) {
    *error = "cannot create a PulseAudio record stream: " + context.LastError();
    return false;
  }
  const std::size_t frame_bytes = pa_frame_size(&spec);
  pa_buffer_attr attr;
  attr.maxlength = static_cast<std::uint32_t>(frame_bytes * static_cast<std::size_t>(options_.rate_hz) * kServerBufferMs / 1000);
  attr.fragsize = static_cast<std::uint32_t>(frame_bytes * static_cast<std::size_t>(block_frames_));
  attr.tlength = attr.prebuf = attr.minreq = static_cast<std::uint32_t>(-1);
  pa_stream_set_read_callback(stream_, &PulseAudioSource::OnRead, this);
  pa_stream_set_suspended_callback(stream_, &PulseAudioSource::OnSuspended, this);
  // ADJUST_LATENCY: the fragment size bounds the whole capture latency, so data arrives every
  // fragment_ms and the arrival-time clock model (header) is fed often and precisely.
  const auto flags = static_cast<pa_stream_flags_t>(PA_STREAM_ADJUST_LATENCY | PA_STREAM_DONT_MOVE |
                                                    PA_STREAM_START_UNMUTED);
  if (pa_stream_connect_record(stream_, source_.empty() ? nullptr : source_.c_str(), &attr, flags) < 0) {
    *error = "cannot record from " + SourceLabel() + " on " + pulse::DescribeServer(options_.server) +
             ": " + context.LastError();
    return false;
  }
  const auto deadline = pulse::Clock::now() + std::chrono::milliseconds(options_.connect_timeout_ms);
  const bool settled = loop_->RunUntil(
      [&] {
        const pa_stream_state_t state = pa_stream_get_state(stream_);
        return state == PA_STREAM_READY || !PA_STREAM_IS_GOOD(state);
      },
      deadline, [this] { return Stopping(); });
  if (settled && pa_stream_get_state(stream_) == PA_STREAM_READY) return true;
  if (Stopping()) return false;
  const std::string server = pulse::DescribeServer(options_.server);
  if (!settled) {
    *error = server + " did not open a record stream from " + SourceLabel() + " in time";
    return false;
  }
  const int code = pa_context_errno(context.get());
  *error = "cannot record from " + SourceLabel() + " on " + server + ": " + pa_strerror(code);
  if (code == PA_ERR_NOENTITY) {
    // Name what is there, so a typo is obvious.
    std::string list_error;
    AudioListOptions list;
    list.server = options_.server;
    list.timeout = std::chrono::milliseconds(options_.connect_timeout_ms);
    const auto sources = ListAudioSources(&list_error, list);
    *error = server + " has no source named '" + source_ + "'";
    if (!sources.empty()) {
      *error += "; its sources:";
      for (const auto& info : sources) *error += " " + info.name;
    }
  }
  return false;
}

void PulseAudioSource::StreamUntilFailure(pulse::Context& context, std::string* error) {
  last_data_ns_ = pulse::NowNs();
  const std::int64_t stall_ns = static_cast<std::int64_t>(options_.stall_timeout_ms) * 1'000'000;
  while (!Stopping()) {
    if (!loop_->Iterate(std::chrono::milliseconds(50))) {
      *error = "libpulse event loop failed";
      return;
    }
    if (!context.good() || !PA_STREAM_IS_GOOD(pa_stream_get_state(stream_))) {
      *error = "PulseAudio stream from " + SourceLabel() + " on " + pulse::DescribeServer(options_.server) +
               " ended: " + context.LastError();
      return;
    }
    const std::int64_t silent_ns = pulse::NowNs() - last_data_ns_;
    std::lock_guard lock(mutex_);
    if (silent_ns > stall_ns && status_.state == AudioState::kStreaming) {
      status_.state = AudioState::kStalled;
      status_.message = "no audio from " + SourceLabel() + " for " + std::to_string(silent_ns / 1'000'000) + " ms";
      ++status_.status_sequence;
    }
  }
}

void PulseAudioSource::CloseStream() {
  suspended_ = false;
  if (!stream_) return;
  pa_stream_set_read_callback(stream_, nullptr, nullptr);
  pa_stream_set_suspended_callback(stream_, nullptr, nullptr);
  pa_stream_disconnect(stream_);
  pa_stream_unref(stream_);
  stream_ = nullptr;
}

void PulseAudioSource::OnRead(pa_stream*, std::size_t, void* self) {
  static_cast<PulseAudioSource*>(self)->ReadAvailable();
}

void PulseAudioSource::OnSuspended(pa_stream* stream, void* self) {
  auto* source = static_cast<PulseAudioSource*>(self);
  source->suspended_ = pa_stream_is_suspended(stream) == 1;
  if (source->suspended_) {
    source->SetState(AudioState::kStalled, "PulseAudio suspended " + source->SourceLabel() + " (no audio until it resumes)");
  } else {
    // The device clock restarts after a pause that the sample counter does not show (nothing was
    // captured): the clock model starts afresh instead of placing new blocks in the past.
    source->clock_window_.clear();
    source->late_since_ns_ = -1;
  }
}

void PulseAudioSource::ReadAvailable() {
  const std::int64_t now_ns = pulse::NowNs();
  const std::size_t frame_bytes = sizeof(float) * static_cast<std::size_t>(options_.channels);
  // Everything unread arrived by now, and its newest sample was captured no later than now.
  const auto readable = static_cast<std::int64_t>(pa_stream_readable_size(stream_) / frame_bytes);
  UpdateClock(now_ns, readable);
  std::uint64_t received = 0, lost = 0;
  const void* data = nullptr;
  std::size_t bytes = 0;
  while (pa_stream_peek(stream_, &data, &bytes) == 0 && bytes > 0) {
    // libpulse aligns record data to whole frames (its queue's base is the frame size).
    const auto frames = static_cast<std::int64_t>(bytes / frame_bytes);
    if (data) {
      AppendFrames(static_cast<const float*>(data), frames);
      received += static_cast<std::uint64_t>(frames);
    } else {
      // A hole: PulseAudio lost these samples. End the block so first_sample shows the gap.
      FlushPending();
      next_sample_ += static_cast<std::uint64_t>(frames);
      lost += static_cast<std::uint64_t>(frames);
    }
    pa_stream_drop(stream_);
  }
  if (received > 0) last_data_ns_ = now_ns;
  std::lock_guard lock(mutex_);
  status_.samples_received += received;
  status_.samples_lost += lost;
  status_.latency_ms = static_cast<double>(now_ns - HostNs(next_sample_)) / 1e6;
  // Data may arrive in the same dispatch that reports the stream ready, before Run() says
  // "streaming": the state must never lag behind blocks a consumer can already see. Data still in
  // flight when the source was suspended does not end the suspension.
  const bool waiting = status_.state == AudioState::kConnecting || (status_.state == AudioState::kStalled && !suspended_);
  if (received > 0 && waiting) {
    status_.state = AudioState::kStreaming;
    status_.message = StreamingMessage();
    ++status_.status_sequence;
  }
}

void PulseAudioSource::UpdateClock(std::int64_t now_ns, std::int64_t readable_frames) {
  const double period_ns = 1e9 / options_.rate_hz;
  // Capture time of sample next_sample_ if the newest unread sample had been captured right now:
  // never earlier than the truth, later by however long the data waited to be read.
  const double capture_ns = static_cast<double>(now_ns) - static_cast<double>(readable_frames) * period_ns;
  if (gap_pending_ && have_clock_) {
    // A new connection continues the counter past the samples the gap would have held.
    const double missing = std::round((capture_ns - static_cast<double>(HostNs(next_sample_))) / period_ns);
    if (missing > 0) {
      FlushPending();
      next_sample_ += static_cast<std::uint64_t>(missing);
      std::lock_guard lock(mutex_);
      status_.samples_lost += static_cast<std::uint64_t>(missing);
    }
    clock_window_.clear();
    late_since_ns_ = -1;
  }
  gap_pending_ = false;
  const double base = capture_ns - static_cast<double>(next_sample_) * period_ns;
  PushMinimum(clock_window_, now_ns, base, kClockWindowNs);
  base_ns_ = clock_window_.front().second;  // (a cleared window restarts from this measurement)
  // Measurements that stay far later than the model for longer than a starved thread needs to
  // catch up mean the stream itself shifted (a suspended source resumed, or the server dropped
  // data): re-anchor on the earliest of them instead of waiting for the window to forget.
  if (base - base_ns_ > kShiftNs) {
    if (late_since_ns_ < 0) {
      late_since_ns_ = now_ns;
      late_min_ns_ = base;
    }
    late_min_ns_ = std::min(late_min_ns_, base);
    if (now_ns - late_since_ns_ >= kShiftWindowNs) {
      clock_window_.clear();
      clock_window_.emplace_back(now_ns, late_min_ns_);
      base_ns_ = late_min_ns_;
      late_since_ns_ = -1;
    }
  } else {
    late_since_ns_ = -1;
  }
  have_clock_ = true;
}

std::int64_t PulseAudioSource::HostNs(std::uint64_t sample) const {
  return std::llround(base_ns_ + static_cast<double>(sample) * 1e9 / options_.rate_hz);
}

void PulseAudioSource::AppendFrames(const float* samples, std::int64_t frames) {
  const int channels = options_.channels;
  while (frames > 0) {
    if (pending_.samples.empty()) {
      pending_.first_sample = next_sample_;
      pending_.host_ns = HostNs(next_sample_);
      pending_.channels = channels;
      pending_.samples.reserve(static_cast<std::size_t>(block_frames_ * channels));
    }
    const std::int64_t take = std::min(frames, block_frames_ - pending_.frames());
    pending_.samples.insert(pending_.samples.end(), samples, samples + take * channels);
    samples += take * channels;
    frames -= take;
    next_sample_ += static_cast<std::uint64_t>(take);
    if (pending_.frames() == block_frames_) Emit(std::exchange(pending_, AudioBlock{}));
  }
}

void PulseAudioSource::FlushPending() {
  if (!pending_.samples.empty()) Emit(std::exchange(pending_, AudioBlock{}));
}

void PulseAudioSource::Emit(AudioBlock block) {
  {
    std::lock_guard lock(mutex_);
    ++status_.blocks_received;
    if (queue_.size() >= queue_capacity_) {
      // Drop-oldest: the newest audio matters most to a live consumer; the jump in first_sample
      // tells it exactly what was lost.
      status_.samples_lost += static_cast<std::uint64_t>(queue_.front().frames());
      queue_.pop_front();
    }
    queue_.push_back(std::move(block));
  }
  block_ready_.notify_one();
}

}  // namespace facecap::acq

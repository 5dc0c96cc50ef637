#include "acquisition/audio/pulse_sink.h"

#include <algorithm>

#include "acquisition/audio/audio_devices.h"
#include "acquisition/audio/pulse_client.h"
#include "core/error.h"

namespace facecap::acq {

PulseAudioSink::PulseAudioSink(std::string url, std::string sink, AudioFormat format, AudioSinkOptions options)
    : url_(std::move(url)), sink_(std::move(sink)), format_(std::move(format)), options_(std::move(options)) {
  options_.Check();
  const pa_channel_map map = pulse::DefaultChannelMap(format_.channels);
  format_.channel_names = pulse::ChannelNames(map);
  loop_ = std::make_unique<pulse::Loop>();
  context_ = std::make_unique<pulse::Context>(*loop_);
  Open();
}

PulseAudioSink::~PulseAudioSink() {
  if (stream_) {
    pa_stream_set_underflow_callback(stream_, nullptr, nullptr);
    pa_stream_disconnect(stream_);
    pa_stream_unref(stream_);
  }
  context_.reset();  // before the loop it runs on
}

std::string PulseAudioSink::SinkLabel() const {
  return sink_.empty() ? std::string("the default sink") : "sink '" + sink_ + "'";
}

void PulseAudioSink::Open() {
  const std::string server = pulse::DescribeServer(options_.server);
  const auto deadline = pulse::Clock::now() + std::chrono::milliseconds(options_.open_timeout_ms);
  std::string error;
  if (!context_->Connect(options_.server, deadline, &error))
    throw IoError("cannot open " + SinkLabel() + " (" + url_ + "): " + error);
  const pa_sample_spec spec = pulse::FloatSpec(format_.rate_hz, format_.channels);
  const pa_channel_map map = pulse::DefaultChannelMap(format_.channels);
  stream_ = pa_stream_new(context_->get(), "facecap playback", &spec, &map);
  if (!stream_) throw IoError("cannot create a playback stream on " + server + ": " + context_->LastError());
  pa_stream_set_underflow_callback(stream_, &PulseAudioSink::OnUnderflow, this);
  const std::size_t frame_bytes = pa_frame_size(&spec);
  const auto bytes_for_ms = [&](int ms) {
    return static_cast<std::uint32_t>(frame_bytes * static_cast<std::size_t>(format_.rate_hz) * static_cast<std::size_t>(ms) / 1000);
  };
  pa_buffer_attr attr;
  attr.maxlength = static_cast<std::uint32_t>(-1);
  attr.tlength = bytes_for_ms(options_.buffer_ms);
  attr.prebuf = static_cast<std::uint32_t>(-1);  // = tlength: start once the buffer is full
  attr.minreq = bytes_for_ms(options_.fragment_ms);
  attr.fragsize = static_cast<std::uint32_t>(-1);
  // ADJUST_LATENCY: buffer_ms bounds the whole write → ear latency, not just the server queue.
  const auto flags = static_cast<pa_stream_flags_t>(PA_STREAM_ADJUST_LATENCY | PA_STREAM_AUTO_TIMING_UPDATE |
                                                    PA_STREAM_INTERPOLATE_TIMING | PA_STREAM_DONT_MOVE |
                                                    PA_STREAM_START_UNMUTED);
  const bool connected =
      pa_stream_connect_playback(stream_, sink_.empty() ? nullptr : sink_.c_str(), &attr, flags, nullptr, nullptr) == 0 &&
      loop_->RunUntil(
          [&] {
            const pa_stream_state_t state = pa_stream_get_state(stream_);
            return state == PA_STREAM_READY || !PA_STREAM_IS_GOOD(state);
          },
          deadline);
  if (connected && pa_stream_get_state(stream_) == PA_STREAM_READY) {
    UpdateTiming();
    return;
  }
  if (PA_STREAM_IS_GOOD(pa_stream_get_state(stream_)))
    throw IoError(server + " did not open " + SinkLabel() + " within " +
                  std::to_string(options_.open_timeout_ms) + " ms");
  const int code = pa_context_errno(context_->get());
  std::string message = "cannot open " + SinkLabel() + " on " + server + ": " + pa_strerror(code);
  if (code == PA_ERR_NOENTITY) {
    std::string list_error;
    AudioListOptions list;
    list.server = options_.server;
    list.timeout = std::chrono::milliseconds(options_.open_timeout_ms);
    const auto sinks = ListAudioSinks(&list_error, list);
    message = server + " has no sink named '" + sink_ + "'";
    if (!sinks.empty()) {
      message += "; its sinks:";
      for (const auto& info : sinks) message += " " + info.name;
    }
  }
  throw IoError(message);
}

void PulseAudioSink::OnUnderflow(pa_stream*, void* self) {
  auto* sink = static_cast<PulseAudioSink*>(self);
  std::lock_guard lock(sink->mutex_);
  ++sink->status_.underruns;
}

void PulseAudioSink::ThrowIfBroken(const char* doing) {
  if (!context_->good() || !PA_STREAM_IS_GOOD(pa_stream_get_state(stream_))) Fail(doing);
}

void PulseAudioSink::Fail(const char* doing) {
  throw IoError(std::string(doing) + " to " + SinkLabel() + " on " + pulse::DescribeServer(options_.server) +
                " failed: " + context_->LastError());
}

void PulseAudioSink::Write(std::span<const float> interleaved) {
  FACECAP_CHECK(interleaved.size() % static_cast<std::size_t>(format_.channels) == 0);
  const std::size_t frame_bytes = sizeof(float) * static_cast<std::size_t>(format_.channels);
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(interleaved.data());
  std::size_t remaining = interleaved.size_bytes();
  const auto stall = std::chrono::milliseconds(options_.stall_timeout_ms);
  auto progress_deadline = pulse::Clock::now() + stall;
  while (remaining > 0) {
    ThrowIfBroken("playback");
    std::size_t writable = pa_stream_writable_size(stream_);
    if (writable == static_cast<std::size_t>(-1)) Fail("playback");
    writable -= writable % frame_bytes;
    if (writable == 0) {
      // The buffer is full: wait for the server's next request, which is what paces us.
      const auto now = pulse::Clock::now();
      if (now >= progress_deadline)
        throw IoError(SinkLabel() + " on " + pulse::DescribeServer(options_.server) + " took no audio for " +
                      std::to_string(options_.stall_timeout_ms) + " ms");
      if (!loop_->Iterate(std::chrono::duration_cast<std::chrono::microseconds>(progress_deadline - now)))
        throw IoError("libpulse event loop failed while writing to " + SinkLabel());
      continue;
    }
    const std::size_t chunk = std::min(writable, remaining);
    // nullptr free callback: libpulse copies the data, so the caller's span may go away.
    if (pa_stream_write(stream_, bytes, chunk, nullptr, 0, PA_SEEK_RELATIVE) < 0) Fail("playback");
    bytes += chunk;
    remaining -= chunk;
    {
      std::lock_guard lock(mutex_);
      status_.frames_written += chunk / frame_bytes;
    }
    progress_deadline = pulse::Clock::now() + stall;
    loop_->Iterate(std::chrono::microseconds(0));  // dispatch requests and timing updates already here
  }
  UpdateTiming();
}

void PulseAudioSink::Drain() {
  ThrowIfBroken("drain");
  std::int64_t buffered_ms = 0;
  {
    std::lock_guard lock(mutex_);
    buffered_ms = std::max<std::int64_t>(0, static_cast<std::int64_t>(status_.latency_ms));
  }
  const auto deadline = pulse::Clock::now() + std::chrono::milliseconds(buffered_ms + options_.stall_timeout_ms);
  if (!pulse::Await(*loop_, pa_stream_drain(stream_, nullptr, nullptr), deadline)) {
    ThrowIfBroken("drain");  // a broken connection explains it better than the timeout
    throw IoError(SinkLabel() + " on " + pulse::DescribeServer(options_.server) +
                  " did not finish playing within " + std::to_string(buffered_ms + options_.stall_timeout_ms) + " ms");
  }
  UpdateTiming();
}

AudioSinkStatus PulseAudioSink::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

void PulseAudioSink::UpdateTiming() {
  pa_usec_t latency_us = 0;
  int negative = 0;
  if (pa_stream_get_latency(stream_, &latency_us, &negative) != 0) return;  // no timing info yet
  const std::int64_t latency_ns = (negative ? -1 : 1) * static_cast<std::int64_t>(latency_us) * 1000;
  const std::int64_t now_ns = pulse::NowNs();
  std::lock_guard lock(mutex_);
  status_.latency_ms = static_cast<double>(latency_ns) / 1e6;
  status_.next_sample_host_ns = now_ns + latency_ns;
}

}  // namespace facecap::acq

// Live audio through a real PulseAudio daemon (one private server per test, so tests run in
// parallel): a seeded chirp + impulses played through AudioSink into a null sink comes back from
// its monitor through AudioSource sample for sample, with contiguous counters and host times that
// place the signal where the sink said it would play, written at real-time pace; a suspended
// source stalls without losing samples; the queue drops oldest and counts it; missing sources and
// sinks, an unreachable server and a server going away are reported by name; device lists.
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "acquisition/audio/audio_devices.h"
#include "acquisition/audio/audio_source.h"
#include "acquisition/audio/pulse_server.h"
#include "core/error.h"
#include "tests/test_support.h"

namespace facecap::acq {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kRate = 48000;
constexpr int kChannels = 2;

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

AudioSourceOptions SourceOptions(const PrivatePulseServer& server) {
  AudioSourceOptions options;
  options.server = server.server();
  options.queue_ms = 20000;  // the test reads after playing; nothing may drop meanwhile
  return options;
}

// A linear chirp (200 Hz → 6 kHz, different phase per channel) with sparse seeded impulses, led by
// a full-scale-ish impulse so the first non-zero recorded sample marks the start exactly.
std::vector<float> MakeSignal(std::int64_t frames) {
  std::mt19937_64 rng = test::Rng(1);
  std::uniform_real_distribution<float> amplitude(-0.5f, 0.5f);
  std::bernoulli_distribution impulse(0.002);
  std::vector<float> signal(static_cast<std::size_t>(frames * kChannels));
  const double duration = static_cast<double>(frames) / kRate;
  for (std::int64_t i = 0; i < frames; ++i) {
    const double t = static_cast<double>(i) / kRate;
    const double phase = 2 * M_PI * (200.0 * t + 0.5 * (6000.0 - 200.0) / duration * t * t);
    for (int c = 0; c < kChannels; ++c) {
      float value = static_cast<float>(0.3 * std::sin(phase + c * 1.3));
      if (impulse(rng)) value += amplitude(rng);
      signal[static_cast<std::size_t>(i * kChannels + c)] = value;
    }
  }
  signal[0] = 0.8f;
  signal[1] = -0.7f;
  return signal;
}

// Waits (for the condition, polling the status channel) up to `limit`.
bool WaitUntil(const std::function<bool()>& condition, std::chrono::milliseconds limit) {
  const auto deadline = Clock::now() + limit;
  while (!condition()) {
    if (Clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

struct Played {
  std::int64_t write_begin_ns = 0;
  std::int64_t writes_done_ns = 0;                // when the last Write returned
  std::vector<std::int64_t> predicted_start_ns;  // sample 0's play time, from each Write's status
  AudioSinkStatus last;
};

// Plays `signal` in 10 ms writes, as the emulated tracker will, and drains.
Played Play(AudioSink& sink, const std::vector<float>& signal) {
  Played played;
  const std::size_t chunk = static_cast<std::size_t>(kRate / 100 * kChannels);
  played.write_begin_ns = NowNs();
  for (std::size_t at = 0; at < signal.size(); at += chunk) {
    sink.Write(std::span<const float>(signal).subspan(at, std::min(chunk, signal.size() - at)));
    const AudioSinkStatus status = sink.status();
    if (status.underruns == 0 && status.next_sample_host_ns != 0)
      played.predicted_start_ns.push_back(status.next_sample_host_ns -
                                          static_cast<std::int64_t>(status.frames_written) * 1'000'000'000 / kRate);
  }
  played.writes_done_ns = NowNs();
  sink.Drain();
  played.last = sink.status();
  return played;
}

TEST(PulseAudioTest, PlayedSignalIsRecordedSampleExactAndPlacedOnTheHostClock) {
  PrivatePulseServer server;
  auto source = OpenAudioSource(server.monitor_url(), SourceOptions(server));
  EXPECT_EQ(source->format().rate_hz, kRate);
  EXPECT_EQ(source->format().channels, kChannels);
  EXPECT_EQ(source->format().channel_names, (std::vector<std::string>{"front-left", "front-right"}));
  source->Start();
  std::vector<AudioBlock> blocks;
  auto first = source->NextBlock(20s);
  ASSERT_TRUE(first) << source->status().message;
  blocks.push_back(std::move(*first));
  EXPECT_EQ(source->status().state, AudioState::kStreaming);

  AudioSinkOptions sink_options;
  sink_options.server = server.server();
  // 200 ms of buffer rides out a starved writer on a loaded machine without an underrun.
  sink_options.buffer_ms = 200;
  auto sink = OpenAudioSink(server.sink_url(), AudioFormat{kRate, kChannels, {}}, sink_options);
  const std::int64_t frames = kRate * 3 / 2;
  const std::vector<float> signal = MakeSignal(frames);
  const Played played = Play(*sink, signal);
  EXPECT_EQ(played.last.frames_written, static_cast<std::uint64_t>(frames));
  ASSERT_FALSE(played.predicted_start_ns.empty());

  // Collect until the recording holds the whole signal after its first non-zero sample, plus
  // 100 ms of the silence after it.
  std::vector<float> recorded = blocks[0].samples;
  std::int64_t start = -1;
  const auto deadline = Clock::now() + 30s;
  while (Clock::now() < deadline) {
    if (start < 0) {
      const auto nonzero = std::find_if(recorded.begin(), recorded.end(), [](float v) { return v != 0.0f; });
      if (nonzero != recorded.end()) start = (nonzero - recorded.begin()) / kChannels;
    }
    if (start >= 0 && static_cast<std::int64_t>(recorded.size()) / kChannels >= start + frames + kRate / 10) break;
    auto block = source->NextBlock(5s);
    ASSERT_TRUE(block) << source->status().message;
    recorded.insert(recorded.end(), block->samples.begin(), block->samples.end());
    blocks.push_back(std::move(*block));
  }
  source->Stop();
  ASSERT_GE(start, 0) << "the played signal never reached the monitor";
  ASSERT_GE(static_cast<std::int64_t>(recorded.size()) / kChannels, start + frames + kRate / 10);

  // Sample-exact: float32 at the sink's own rate passes PulseAudio without conversion.
  float max_error = 0.0f;
  for (std::size_t i = 0; i < signal.size(); ++i)
    max_error = std::max(max_error, std::abs(recorded[static_cast<std::size_t>(start * kChannels) + i] - signal[i]));
  EXPECT_LE(max_error, 1e-6f);
  // The very first samples arrive too (the private server's sink does not rewind, see pulse_server.cpp).
  EXPECT_EQ(recorded[static_cast<std::size_t>(start * kChannels)], 0.8f);
  const auto after = recorded.begin() + (start + frames) * kChannels;
  EXPECT_TRUE(std::all_of(after, after + kRate / 10 * kChannels, [](float v) { return v == 0.0f; }));

  // Counters contiguous from 0, every block 10 ms, nothing lost.
  const AudioStatus status = source->status();
  EXPECT_EQ(status.samples_lost, 0u);
  EXPECT_EQ(blocks.front().first_sample, 0u);
  std::vector<double> offsets_ms;  // host_ns − first_sample / rate, per block
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    EXPECT_EQ(blocks[b].channels, kChannels);
    EXPECT_EQ(blocks[b].frames(), kRate / 100) << b;
    if (b > 0) {
      ASSERT_EQ(blocks[b].first_sample, blocks[b - 1].first_sample + static_cast<std::uint64_t>(blocks[b - 1].frames())) << b;
    }
    offsets_ms.push_back(static_cast<double>(blocks[b].host_ns - blocks.front().host_ns) / 1e6 -
                         static_cast<double>(blocks[b].first_sample) * 1e3 / kRate);
  }
  const auto [low, high] = std::minmax_element(offsets_ms.begin(), offsets_ms.end());

  // The clock model only moves when a better (earlier) measurement comes, in practice during the
  // first blocks (≈ 3 ms measured, up to 10 ms on a monitor while the sink settles its latency).
  EXPECT_LT(*high - *low, 30.0);

  // Placement: where the recording puts the signal's first sample on the host clock, against when
  // the sink said sample 0 would play (median of its estimates) and when the writes began.
  const std::size_t k = static_cast<std::size_t>(start / (kRate / 100));
  ASSERT_LT(k, blocks.size());
  const double start_ns = static_cast<double>(blocks[k].host_ns) +
                          static_cast<double>(start - static_cast<std::int64_t>(blocks[k].first_sample)) * 1e9 / kRate;
  std::vector<std::int64_t> predicted = played.predicted_start_ns;
  std::sort(predicted.begin(), predicted.end());
  const double predicted_spread_ms = static_cast<double>(predicted.back() - predicted.front()) / 1e6;
  const double predicted_ns = static_cast<double>(predicted[predicted.size() / 2]);
  const double vs_sink_ms = (start_ns - predicted_ns) / 1e6;
  const double vs_write_ms = (start_ns - static_cast<double>(played.write_begin_ns)) / 1e6;
  std::printf("placement: %.2f ms after the sink's estimate (its estimates spread %.2f ms), %.2f ms after Write "
              "began; blocks' host offsets spread %.3f ms; source latency %.2f ms, sink latency %.2f ms, %zu blocks, "
              "max |error| %.3g, sink underruns %llu, pace: last Write returned %.1f ms before the end played\n",
              vs_sink_ms, predicted_spread_ms, vs_write_ms, *high - *low, status.latency_ms, played.last.latency_ms,
              blocks.size(), static_cast<double>(max_error), static_cast<unsigned long long>(played.last.underruns),
              (start_ns + static_cast<double>(frames) * 1e9 / kRate - static_cast<double>(played.writes_done_ns)) / 1e6);
  EXPECT_LT(std::abs(vs_sink_ms), 30.0);
  // The signal cannot play before it was written; it starts once the sink's buffer is full, which
  // the first writes do at once (the margin is for a starved writer).
  EXPECT_GT(vs_write_ms, -30.0);
  EXPECT_LT(vs_write_ms, sink_options.buffer_ms + 100.0);
  // Real-time pace: the last Write returned no earlier than the buffer's length before the
  // signal's end was played (one-sided, so a slow machine cannot break it).
  const double end_ns = start_ns + static_cast<double>(frames) * 1e9 / kRate;
  EXPECT_LT((end_ns - static_cast<double>(played.writes_done_ns)) / 1e6, sink_options.buffer_ms + 30.0);
  EXPECT_LE(played.last.underruns, 1u) << "underruns besides the one a drain may end with";
}

TEST(PulseAudioTest, FullQueueDropsOldestAndCountsTheLoss) {
  PrivatePulseServer server;
  AudioSourceOptions options = SourceOptions(server);
  options.queue_ms = 50;  // 5 blocks
  auto source = OpenAudioSource(server.monitor_url(), options);
  source->Start();
  ASSERT_TRUE(WaitUntil([&] { return source->status().samples_lost >= static_cast<std::uint64_t>(kRate / 10); }, 20s))
      << source->status().message;
  source->Stop();
  const AudioStatus status = source->status();
  std::vector<AudioBlock> blocks;
  while (auto block = source->NextBlock(0ms)) blocks.push_back(std::move(*block));
  ASSERT_FALSE(blocks.empty());
  EXPECT_LE(blocks.size(), 5u);
  // Everything before the queued blocks was dropped, oldest first: the counter shows exactly that.
  EXPECT_EQ(blocks.front().first_sample, status.samples_lost);
  std::uint64_t queued = 0;
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    if (b > 0) {
      EXPECT_EQ(blocks[b].first_sample, blocks[b - 1].first_sample + static_cast<std::uint64_t>(blocks[b - 1].frames()));
    }
    queued += static_cast<std::uint64_t>(blocks[b].frames());
  }
  EXPECT_EQ(status.samples_received, status.samples_lost + queued);
  EXPECT_EQ(status.state, AudioState::kFinished);
  source->Stop();  // idempotent
  EXPECT_FALSE(source->NextBlock(10ms));
}

TEST(PulseAudioTest, SuspendedSourceStallsKeepsItsCounterAndMovesItsClock) {
  PrivatePulseServer server;
  auto source = OpenAudioSource(server.monitor_url(), SourceOptions(server));
  source->Start();
  std::vector<AudioBlock> before;
  auto first = source->NextBlock(20s);
  ASSERT_TRUE(first) << source->status().message;
  before.push_back(std::move(*first));
  const std::int64_t suspend_ns = NowNs();
  server.SetSuspended(true);
  ASSERT_TRUE(WaitUntil([&] { return source->status().state == AudioState::kStalled; }, 20s));
  EXPECT_NE(source->status().message.find("suspended"), std::string::npos) << source->status().message;
  // A pause of known length: the point of this wait is the time passing, not an event.
  std::this_thread::sleep_for(300ms);
  while (auto block = source->NextBlock(0ms)) before.push_back(std::move(*block));
  server.SetSuspended(false);
  const std::int64_t resume_ns = NowNs();
  std::vector<AudioBlock> after;
  while (after.size() < 30) {  // 300 ms: long enough for the clock model to settle
    auto block = source->NextBlock(20s);
    ASSERT_TRUE(block) << source->status().message;
    after.push_back(std::move(*block));
  }
  EXPECT_EQ(source->status().state, AudioState::kStreaming);
  EXPECT_EQ(source->status().samples_lost, 0u);
  // Nothing was captured during the pause, so nothing is missing from the counter …
  const AudioBlock& last = before.back();
  EXPECT_EQ(after.front().first_sample, last.first_sample + static_cast<std::uint64_t>(last.frames()));
  // … but the host clock moved on by the pause (the blocks rendered before the suspension took
  // effect may make the measured pause a little longer than the true one, never shorter).
  const AudioBlock& settled = after.back();
  const double jump_ms = (static_cast<double>(settled.host_ns - last.host_ns) -
                          static_cast<double>(settled.first_sample - last.first_sample) * 1e9 / kRate) / 1e6;
  const double pause_ms = static_cast<double>(resume_ns - suspend_ns) / 1e6;
  std::printf("suspension: host clock jumped %.1f ms over a %.1f ms pause\n", jump_ms, pause_ms);
  EXPECT_GT(jump_ms, 300.0 - 30.0);
  EXPECT_LT(jump_ms, pause_ms + 30.0);
  source->Stop();
}

TEST(PulseAudioTest, MissingSourceIsReportedWithTheServerAndTheSourcesThere) {
  PrivatePulseServer server;
  auto source = OpenAudioSource("pulse://nosuch.monitor", SourceOptions(server));
  source->Start();
  ASSERT_TRUE(WaitUntil([&] { return source->status().state == AudioState::kDisconnected; }, 20s));
  const std::string message = source->status().message;
  EXPECT_NE(message.find("nosuch.monitor"), std::string::npos) << message;
  EXPECT_NE(message.find(server.server()), std::string::npos) << message;
  EXPECT_NE(message.find(server.monitor_name()), std::string::npos) << message;
  EXPECT_FALSE(source->NextBlock(0ms));
  source->Stop();
  EXPECT_EQ(source->status().state, AudioState::kDisconnected);  // the error stays readable
}

TEST(PulseAudioTest, UnreachableServerIsReportedByNameWithoutHanging) {
  test::TempDir dir;
  const std::string nowhere = "unix:" + (dir / "native").string();
  AudioSourceOptions options;
  options.server = nowhere;
  auto source = OpenAudioSource("pulse://default", options);
  source->Start();
  ASSERT_TRUE(WaitUntil([&] { return source->status().state == AudioState::kDisconnected; }, 20s));
  EXPECT_NE(source->status().message.find(nowhere), std::string::npos) << source->status().message;
  source->Stop();

  std::string error = "stale";
  AudioListOptions list;
  list.server = nowhere;
  EXPECT_TRUE(ListAudioSources(&error, list).empty());
  EXPECT_NE(error.find(nowhere), std::string::npos) << error;

  AudioSinkOptions sink_options;
  sink_options.server = nowhere;
  try {
    OpenAudioSink("pulse://fcsink", AudioFormat{}, sink_options);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(nowhere), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fcsink"), std::string::npos) << e.what();
  }
}

TEST(PulseAudioTest, MissingSinkThrowsNamingItAndTheSinksThere) {
  PrivatePulseServer server;
  AudioSinkOptions options;
  options.server = server.server();
  try {
    OpenAudioSink("pulse://nosuch", AudioFormat{}, options);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'nosuch'"), std::string::npos) << message;
    EXPECT_NE(message.find(server.server()), std::string::npos) << message;
    EXPECT_NE(message.find(server.sink_name()), std::string::npos) << message;
  }
}

TEST(PulseAudioTest, ListsShowTheNullSinkAndItsMonitor) {
  PrivatePulseServerOptions server_options;
  server_options.sink_name = "listsink";
  PrivatePulseServer server(server_options);
  AudioListOptions list;
  list.server = server.server();
  std::string error;
  const auto sources = ListAudioSources(&error, list);
  EXPECT_EQ(error, "");
  const auto monitor = std::find_if(sources.begin(), sources.end(), [](const auto& s) { return s.name == "listsink.monitor"; });
  ASSERT_NE(monitor, sources.end());
  EXPECT_TRUE(monitor->is_monitor);
  EXPECT_EQ(monitor->rate_hz, 48000);
  EXPECT_EQ(monitor->channels, 2);
  EXPECT_EQ(monitor->Url(), "pulse://listsink.monitor");
  const auto sinks = ListAudioSinks(&error, list);
  ASSERT_EQ(sinks.size(), 1u);
  EXPECT_EQ(sinks[0].name, "listsink");
  EXPECT_FALSE(sinks[0].is_monitor);
}

TEST(PulseAudioTest, ServerGoingAwayBecomesADisconnectedState) {
  PrivatePulseServer server;
  auto source = OpenAudioSource(server.monitor_url(), SourceOptions(server));
  source->Start();
  ASSERT_TRUE(source->NextBlock(20s)) << source->status().message;
  server.Kill();
  ASSERT_TRUE(WaitUntil([&] { return source->status().state == AudioState::kDisconnected; }, 20s));
  EXPECT_NE(source->status().message.find(server.server()), std::string::npos) << source->status().message;
  source->Stop();
}

TEST(PulseAudioTest, SinkWriteThrowsWhenTheServerGoesAway) {
  PrivatePulseServer server;
  AudioSinkOptions options;
  options.server = server.server();
  auto sink = OpenAudioSink(server.sink_url(), AudioFormat{kRate, kChannels, {}}, options);
  const std::vector<float> second(static_cast<std::size_t>(kRate * kChannels), 0.1f);
  sink->Write(std::span<const float>(second).first(static_cast<std::size_t>(kRate / 10 * kChannels)));
  server.Kill();
  try {
    sink->Write(second);  // would take a second at real-time pace; the server is gone
    sink->Drain();
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(server.server()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(server.sink_name()), std::string::npos) << e.what();
  }
}

TEST(PulseAudioTest, PrivateServerThatCannotStartSaysWhy) {
  PrivatePulseServerOptions options;
  options.program = "facecap-no-such-daemon";
  try {
    PrivatePulseServer server(options);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("facecap-no-such-daemon"), std::string::npos) << e.what();
  }
  options.program = "/bin/false";  // starts, then exits at once
  try {
    PrivatePulseServer server(options);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("exited while starting"), std::string::npos) << e.what();
  }
  options.sink_name = "bad name";
  EXPECT_THROW(PrivatePulseServer{options}, OptionsError);
}

TEST(PulseAudioTest, BadUrlsAndOptionsAreNamed) {
  try {
    OpenAudioSource("alsa://hw:0");
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("alsa://hw:0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("pulse://"), std::string::npos) << e.what();
  }
  EXPECT_THROW(OpenAudioSource("pulse://"), OptionsError);
  EXPECT_THROW(OpenAudioSink("pulse://a/b", AudioFormat{}), OptionsError);
  AudioSourceOptions options;
  options.rate_hz = 0;
  try {
    OpenAudioSource("pulse://default", options);
    FAIL() << "expected OptionsError";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("rate_hz = 0"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ParsePulseUrl("pulse://default", "source"), "");
  EXPECT_EQ(ParsePulseUrl("pulse://fcsink.monitor", "source"), "fcsink.monitor");
}

}  // namespace
}  // namespace facecap::acq

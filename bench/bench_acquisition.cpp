// Acquisition throughput and latency over loopback: the emulated QTM tracker streams a take
// (3DRes + Analog) in real time to a QTM RT client whose frames go through the crash-safe recorder,
// for 60 s. Reports frames served/received, dropped frames, receive → journal latency (p50, p99,
// max) and CPU use of the whole process (tracker emulator included) as a share of one core.
// Goal (issue 4): 1000 Hz × 200 markers + 8 analog channels at 10 kHz with 0 drops and p99 < 2 ms.
#include <sys/resource.h>

#include <time.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "acquisition/qtm/qtm_client.h"
#include "acquisition/qtm/tracker_server.h"
#include "acquisition/recorder/recorder.h"
#include "bench/generated_take.h"

namespace {

using Clock = std::chrono::steady_clock;

double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

std::int64_t NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

void StreamIntoRecorder(benchmark::State& state, int markers, double rate_hz, int analog, double analog_rate_hz) {
  facecap::bench::GeneratedTakeSpec spec;
  spec.markers = markers;
  spec.rate_hz = rate_hz;
  // FACECAP_BENCH_SECONDS shortens the run for quick comparisons (default: the 60 s).
  spec.seconds = std::getenv("FACECAP_BENCH_SECONDS") ? std::atof(std::getenv("FACECAP_BENCH_SECONDS")) : 60.0;
  spec.analog_channels = analog;
  spec.analog_rate_hz = analog_rate_hz;
  spec.missing_fraction = 0.0;
  const facecap::core::Take take = facecap::bench::GenerateTake(spec);
  const auto session = std::filesystem::temp_directory_path() / ("facecap_bench_acq_" + std::to_string(std::random_device{}()));
  for (auto _ : state) {
    std::filesystem::remove_all(session);
    std::filesystem::create_directories(session);
    facecap::acq::qtm::EmulatedTrackerOptions tracker_options;
    tracker_options.port = 0;
    tracker_options.autostart = false;
    facecap::acq::qtm::EmulatedTracker tracker({take}, tracker_options);
    tracker.Start();
    facecap::acq::qtm::QtmClientOptions client_options;
    client_options.port = tracker.port();
    client_options.queue_capacity = 1 << 16;
    // FACECAP_BENCH_UDP=1: Data packets over UDP (qtm://…?udp=1) instead of the TCP stream.
    client_options.udp = std::getenv("FACECAP_BENCH_UDP") && std::atoi(std::getenv("FACECAP_BENCH_UDP")) != 0;
    facecap::acq::qtm::QtmClient client(client_options);
    client.Start();
    while (client.status().state != facecap::acq::SourceState::kStreaming) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    facecap::acq::RecorderOptions recorder_options;
    if (const char* flush = std::getenv("FACECAP_BENCH_FLUSH_MS")) recorder_options.journal.flush_interval_ms = std::atoi(flush);
    facecap::acq::TakeRecorder recorder(recorder_options);
    facecap::acq::TakeInfo info;
    info.take_id = "bench-neutral-1";
    recorder.Begin(session, info, client.description());
    const double cpu_start = CpuSeconds();
    const auto wall_start = Clock::now();
    client.StartCapture();
    bool stopped = false;
    auto last = Clock::now();
    std::uint64_t received = 0;
    // Where the receive → journal time goes: queue (HandleFrame stamp → NextFrame returned) and
    // Add (NextFrame returned → Add returned), both on the recorder's clock (CLOCK_MONOTONIC).
    std::vector<double> queue_ms, add_ms;
    queue_ms.reserve(1 << 20);
    add_ms.reserve(1 << 20);
    while (!(stopped && Clock::now() - last > std::chrono::milliseconds(200)) && Clock::now() - last < std::chrono::seconds(5)) {
      if (auto frame = client.NextFrame(std::chrono::milliseconds(10))) {
        const std::int64_t popped = NowNs();
        recorder.Add(*frame);
        queue_ms.push_back(static_cast<double>(popped - frame->received_ns) * 1e-6);
        add_ms.push_back(static_cast<double>(NowNs() - popped) * 1e-6);
        ++received;
        last = Clock::now();
      }
      for (const auto& event : client.TakeEvents())
        if (event.kind == facecap::acq::SourceEvent::Kind::kCaptureStopped) stopped = true;
    }
    const double wall = std::chrono::duration<double>(Clock::now() - wall_start).count();
    const double cpu = CpuSeconds() - cpu_start;
    const facecap::acq::RecorderStats stats = recorder.stats();
    const facecap::acq::TakeSummary summary = recorder.Finish();
    client.Stop();
    tracker.Stop();
    state.counters["frames_served"] = static_cast<double>(tracker.frames_served());
    state.counters["frames_received"] = static_cast<double>(received);
    state.counters["dropped"] = static_cast<double>(summary.dropped_frames + client.status().frames_dropped);
    state.counters["p50_ms"] = stats.p50_ms;
    state.counters["p99_ms"] = stats.p99_ms;
    state.counters["max_ms"] = stats.max_ms;
    state.counters["queue_p99_ms"] = Percentile(queue_ms, 0.99);
    state.counters["queue_max_ms"] = Percentile(queue_ms, 1.0);
    state.counters["add_p99_ms"] = Percentile(add_ms, 0.99);
    state.counters["add_max_ms"] = Percentile(add_ms, 1.0);
    state.counters["cpu_share_of_one_core"] = cpu / wall;
    state.SetIterationTime(wall);
  }
  std::filesystem::remove_all(session);
}

void BM_Stream1000HzX200MarkersPlus8Analog10kHz(benchmark::State& state) { StreamIntoRecorder(state, 200, 1000, 8, 10000); }
void BM_Stream60HzX29Markers(benchmark::State& state) { StreamIntoRecorder(state, 29, 60, 0, 600); }

}  // namespace

BENCHMARK(BM_Stream1000HzX200MarkersPlus8Analog10kHz)->Unit(benchmark::kSecond)->Iterations(1)->UseManualTime();
BENCHMARK(BM_Stream60HzX29Markers)->Unit(benchmark::kSecond)->Iterations(1)->UseManualTime();
BENCHMARK_MAIN();

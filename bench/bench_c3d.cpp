// C3D throughput on the one-hour take (100 markers @ 200 Hz, 8 analog channels @ 2 kHz): parsing
// from memory and serialising, float and int16 storage. Figures are MB/s of C3D bytes.
// BM_ReadC3dFile reads a ~1 GB float C3D from a file in the page cache into a take through the
// public path (ReadC3dWithRepairs: memory-mapped); BM_InfoC3dFile does what `facecap info` does
// (SummariseC3d: counted from the file's pages, no take); the goal is under 1.5 s (issue 20).
// BM_FirstTouchOfTakeMemory is the floor of the first: writing the take's bytes into fresh memory.
// Peak memory: run one alone under /usr/bin/time -v (--benchmark_filter=BM_InfoC3dFile).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <set>
#include <span>
#include <string>

#include "bench/generated_take.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"

namespace {

using facecap::io::C3dWriteOptions;

const facecap::core::Take& HourTake() {
  static const facecap::core::Take take = facecap::bench::GenerateTake();
  return take;
}

const std::string& HourFile(C3dWriteOptions::Storage storage) {
  static std::string float_file, int16_file;
  std::string& file = storage == C3dWriteOptions::Storage::kFloat ? float_file : int16_file;
  if (file.empty()) {
    C3dWriteOptions options;
    options.storage = storage;
    file = facecap::io::SerializeC3d(HourTake(), options);
  }
  return file;
}

void Parse(benchmark::State& state, C3dWriteOptions::Storage storage) {
  const std::string& file = HourFile(storage);
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  for (auto _ : state) {
    facecap::core::Take take = facecap::io::ParseC3d(bytes, "hour.c3d");
    benchmark::DoNotOptimize(take.positions.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(file.size()));
}

void Serialize(benchmark::State& state, C3dWriteOptions::Storage storage) {
  C3dWriteOptions options;
  options.storage = storage;
  std::size_t size = 0;
  for (auto _ : state) {
    const std::string file = facecap::io::SerializeC3d(HourTake(), options);
    size = file.size();
    benchmark::DoNotOptimize(file.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(size));
}

// A float C3D of about 1 GB (100 markers @ 200 Hz and 8 analog channels @ 2 kHz for 2 800 s: 1 920
// bytes a frame) in the temp folder, written once per run and removed at exit. Having just been
// written, it is in the page cache. FACECAP_BENCH_C3D=<file> reads that file instead, writing it first if it does not exist (kept).
class GigabyteFile {
 public:
  GigabyteFile()
      : path_(std::filesystem::temp_directory_path() / ("facecap_bench_c3d_" + std::to_string(::getpid()) + ".c3d")) {
    if (const char* given = std::getenv("FACECAP_BENCH_C3D"); given != nullptr && *given != '\0') {
      path_ = given;
      owned_ = false;
    }
    if (owned_ || !std::filesystem::exists(path_)) {
      facecap::bench::GeneratedTakeSpec spec;
      spec.seconds = 2800.0;
      facecap::io::WriteC3d(facecap::bench::GenerateTake(spec), path_);
    }
    size_ = std::filesystem::file_size(path_);
  }
  ~GigabyteFile() {
    std::error_code ignored;
    if (owned_) std::filesystem::remove(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }
  std::uintmax_t size() const { return size_; }

 private:
  std::filesystem::path path_;
  bool owned_ = true;
  std::uintmax_t size_ = 0;
};

const GigabyteFile& Gigabyte() {
  static const GigabyteFile file;
  return file;
}

void BM_ReadC3dFile(benchmark::State& state) {
  const GigabyteFile& file = Gigabyte();
  for (auto _ : state) {
    facecap::io::C3dReadResult read = facecap::io::ReadC3dWithRepairs(file.path());
    benchmark::DoNotOptimize(read.take.positions.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * file.size()));
}

// The path before issue 20, for comparison: the whole file copied into memory, then parsed.
void BM_ReadC3dFileByCopy(benchmark::State& state) {
  const GigabyteFile& file = Gigabyte();
  for (auto _ : state) {
    const std::string bytes = facecap::io::ReadFileBytes(file.path());
    facecap::io::C3dReadResult read = facecap::io::ParseC3dWithRepairs(
        std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), file.path().string());
    benchmark::DoNotOptimize(read.take.positions.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * file.size()));
}

// What `facecap info` does (cmd_info.cpp): the summary read (SummariseC3d: the samples counted
// from the file's pages, no take allocated), the share of present samples, the labels.
void BM_InfoC3dFile(benchmark::State& state) {
  const GigabyteFile& file = Gigabyte();
  double present = 0.0;
  for (auto _ : state) {
    const facecap::io::C3dSummary summary = facecap::io::SummariseC3d(file.path());
    present = summary.samples.PresentFraction();
    const std::set<std::string> labels(summary.read.take.marker_names.begin(), summary.read.take.marker_names.end());
    benchmark::DoNotOptimize(labels.size());
    benchmark::DoNotOptimize(summary.read.warnings.size());
  }
  state.counters["present"] = present;
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * file.size()));
}

// The floor under any reader that builds the take: writing as many bytes as the gigabyte file's
// take holds (positions, residuals, masks, flags, analog) into fresh memory, once. In a VM whose
// host backs guest pages on first touch this, not decoding, bounds BM_ReadC3dFile.
void BM_FirstTouchOfTakeMemory(benchmark::State& state) {
  const GigabyteFile& file = Gigabyte();
  // A marker sample is 12 + 4 + 1 + 1 bytes of the take (positions, residual, mask, flag), an
  // analog sample 4.
  const facecap::io::C3dSummary summary = facecap::io::SummariseC3d(file.path());
  const facecap::core::Take& shape = summary.read.take;
  const double analog_per_frame = shape.analog.empty() || shape.rate_hz <= 0 ? 0.0 : shape.analog.front().rate_hz / shape.rate_hz;
  const auto frames = static_cast<std::size_t>(summary.samples.frames);
  const std::size_t take_bytes =
      frames * (18 * static_cast<std::size_t>(shape.marker_count()) +
                4 * static_cast<std::size_t>(analog_per_frame * static_cast<double>(shape.analog.size())));
  for (auto _ : state) {
    std::unique_ptr<float[]> memory(new float[take_bytes / sizeof(float)]);  // not value-initialised
    for (std::size_t i = 0; i < take_bytes / sizeof(float); i += 1) memory[i] = static_cast<float>(i);
    benchmark::DoNotOptimize(memory.get());
  }
  state.counters["take_MB"] = static_cast<double>(take_bytes) / 1e6;
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * take_bytes));
}

void BM_ParseC3dFloat(benchmark::State& state) { Parse(state, C3dWriteOptions::Storage::kFloat); }
void BM_ParseC3dInt16(benchmark::State& state) { Parse(state, C3dWriteOptions::Storage::kInt16); }
void BM_SerializeC3dFloat(benchmark::State& state) { Serialize(state, C3dWriteOptions::Storage::kFloat); }
void BM_SerializeC3dInt16(benchmark::State& state) { Serialize(state, C3dWriteOptions::Storage::kInt16); }

BENCHMARK(BM_ReadC3dFile)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(5.0);
BENCHMARK(BM_InfoC3dFile)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(5.0);
BENCHMARK(BM_FirstTouchOfTakeMemory)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_ReadC3dFileByCopy)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(5.0);
BENCHMARK(BM_ParseC3dFloat)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_ParseC3dInt16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_SerializeC3dFloat)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_SerializeC3dInt16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();

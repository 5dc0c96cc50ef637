// C3D throughput on the one-hour take (100 markers @ 200 Hz, 8 analog channels @ 2 kHz): parsing
// from memory and serialising, float and int16 storage. Figures are MB/s of C3D bytes.
#include <benchmark/benchmark.h>

#include <span>
#include <string>

#include "bench/generated_take.h"
#include "core/io/c3d.h"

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

void BM_ParseC3dFloat(benchmark::State& state) { Parse(state, C3dWriteOptions::Storage::kFloat); }
void BM_ParseC3dInt16(benchmark::State& state) { Parse(state, C3dWriteOptions::Storage::kInt16); }
void BM_SerializeC3dFloat(benchmark::State& state) { Serialize(state, C3dWriteOptions::Storage::kFloat); }
void BM_SerializeC3dInt16(benchmark::State& state) { Serialize(state, C3dWriteOptions::Storage::kInt16); }

BENCHMARK(BM_ParseC3dFloat)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_ParseC3dInt16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_SerializeC3dFloat)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_SerializeC3dInt16)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();

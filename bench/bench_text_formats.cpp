// Text marker formats on the one-hour take (100 markers at 200 Hz, 8 analog at 2 kHz): QTM TSV and
// TRC parse and serialise throughput in MB/s of text. The take and its texts are built once.
#include <benchmark/benchmark.h>

#include "bench/generated_take.h"
#include "core/io/qtm_tsv.h"
#include "core/io/trc.h"

namespace {

const facecap::core::Take& Take() {
  static const facecap::core::Take take = facecap::bench::GenerateTake();
  return take;
}
const std::string& TsvText() {
  static const std::string text = facecap::io::SerializeQtmTsv(Take());
  return text;
}
const std::string& TrcText() {
  static const std::string text = facecap::io::SerializeTrc(Take());
  return text;
}

void BM_ParseQtmTsv(benchmark::State& state) {
  const std::string& text = TsvText();
  for (auto _ : state) benchmark::DoNotOptimize(facecap::io::ParseQtmTsv(text, "bench.tsv"));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}

void BM_SerializeQtmTsv(benchmark::State& state) {
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = facecap::io::SerializeQtmTsv(Take());
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

void BM_ParseTrc(benchmark::State& state) {
  const std::string& text = TrcText();
  for (auto _ : state) benchmark::DoNotOptimize(facecap::io::ParseTrc(text, "bench.trc"));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}

void BM_SerializeTrc(benchmark::State& state) {
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = facecap::io::SerializeTrc(Take());
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}

// One iteration is several seconds of work on gigabytes of text: more would only add minutes.
BENCHMARK(BM_ParseQtmTsv)->Unit(benchmark::kSecond)->Iterations(2);
BENCHMARK(BM_SerializeQtmTsv)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_ParseTrc)->Unit(benchmark::kSecond)->Iterations(2);
BENCHMARK(BM_SerializeTrc)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();

// The C3D reader's data section: every frame decoded into the take (or its present samples
// counted), per storage and processor, on all cores for large files.
#include <algorithm>

#include "core/io/c3d_decode.h"
#include "core/io/c3d_internal.h"
#include "core/io/mapped_file.h"
#include "core/parallel.h"

namespace facecap::io::c3d {
namespace {

// Calls `work(begin, end)` over frames [0, frames): large files on all cores in contiguous frame
// ranges (the work cannot throw). From a mapped file each range goes in pieces of about 8 MB: read
// ahead in one call, worked on, then given back, so the file's pages never add up to a second copy
// of the take in this process. `work` gets the thread's index as its first argument.
template <typename Work>
void ForFramePieces(std::uint64_t data_start, std::uint64_t frame_bytes, std::uint64_t frames, const MappedFile* file,
                    std::uint64_t threads, Work work) {
  const std::uint64_t piece =
      file == nullptr ? frames : std::max<std::uint64_t>(1, (std::uint64_t{8} << 20) / std::max<std::uint64_t>(frame_bytes, 1));
  core::ParallelFor(threads, static_cast<int>(threads), [&](std::size_t t) {
    const std::uint64_t end = frames * (t + 1) / threads;
    for (std::uint64_t begin = frames * t / threads; begin < end; begin += piece) {
      const std::uint64_t stop = std::min(end, begin + piece);
      if (file != nullptr) file->Prefetch(data_start + begin * frame_bytes, (stop - begin) * frame_bytes);
      work(t, begin, stop);
      if (file != nullptr) file->Release(data_start + begin * frame_bytes, (stop - begin) * frame_bytes);
    }
  });
}

std::uint64_t ThreadsFor(std::uint64_t bytes) {
  return bytes < (std::uint64_t{64} << 20) ? 1
                                           : std::clamp<std::uint64_t>(static_cast<std::uint64_t>(core::HardwareThreads()), 1, 8);
}

// Calls `with(load_point, load_analog)` with the loaders of the storage and processor, so every
// inner loop is compiled once per storage with no dispatch per sample.
template <typename With>
void WithLoaders(const Storage& storage, With with) {
  const Processor processor = storage.processor;
  if (storage.float_storage && processor == Processor::kIntel) {
    with([](const std::uint8_t* p, float* v) { std::memcpy(v, p, 16); }, [](const std::uint8_t* p) { return LoadIntelFloat(p); });
  } else if (storage.float_storage) {
    with(
        [processor](const std::uint8_t* p, float* v) {
          for (int i = 0; i < 4; ++i) v[i] = LoadFloat(p + 4 * i, processor);
        },
        [processor](const std::uint8_t* p) { return LoadFloat(p, processor); });
  } else {
    const bool unsigned_analog = storage.unsigned_analog;
    with(
        [processor](const std::uint8_t* p, float* v) {
          for (int i = 0; i < 4; ++i) v[i] = LoadI16(p + 2 * i, processor);
        },
        [processor, unsigned_analog](const std::uint8_t* p) {
          return unsigned_analog ? static_cast<float>(LoadU16(p, processor)) : static_cast<float>(LoadI16(p, processor));
        });
  }
}

}  // namespace

void DecodeAllFrames(const std::uint8_t* file_bytes, std::uint64_t data_start, const FrameLayout& layout,
                     std::uint64_t frames, const Storage& storage, const MappedFile* file, core::Take& take) {
  const std::uint8_t* data = file_bytes + data_start;
  WithLoaders(storage, [&](auto load_point, auto load_analog) {
    ForFramePieces(data_start, layout.frame_bytes, frames, file, ThreadsFor(frames * layout.frame_bytes),
                   [&](std::size_t, std::uint64_t begin, std::uint64_t end) {
                     DecodeFrames(data, layout, begin, end, take, load_point, load_analog);
                   });
  });
}

std::vector<std::int64_t> CountPresentSamples(const std::uint8_t* file_bytes, std::uint64_t data_start,
                                              const FrameLayout& layout, std::uint64_t frames,
                                              const Storage& storage, const MappedFile* file) {
  const std::uint8_t* data = file_bytes + data_start;
  const std::uint64_t threads = ThreadsFor(frames * layout.frame_bytes);
  // One row of counters per thread (bounded by the markers the file declares and 8 threads).
  std::vector<std::vector<std::int64_t>> per_thread(threads, std::vector<std::int64_t>(layout.points, 0));
  WithLoaders(storage, [&](auto load_point, auto) {
    ForFramePieces(data_start, layout.frame_bytes, frames, file, threads,
                   [&](std::size_t t, std::uint64_t begin, std::uint64_t end) {
                     CountPresentFrames(data, layout, begin, end, per_thread[t].data(), load_point);
                   });
  });
  std::vector<std::int64_t> present(layout.points, 0);
  for (const auto& counts : per_thread)
    for (std::size_t m = 0; m < counts.size(); ++m) present[m] += counts[m];
  return present;
}

}  // namespace facecap::io::c3d

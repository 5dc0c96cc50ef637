// The C3D reader's data section: every frame decoded into the take, per storage and processor, on
// all cores for large files.
#include <algorithm>

#include "core/io/c3d_decode.h"
#include "core/io/c3d_internal.h"
#include "core/io/mapped_file.h"
#include "core/parallel.h"

namespace facecap::io::c3d {

void DecodeAllFrames(const std::uint8_t* file_bytes, std::uint64_t data_start, const FrameLayout& layout,
                     std::uint64_t frames, const Storage& storage, const MappedFile* file, core::Take& take) {
  const std::uint8_t* data = file_bytes + data_start;
  const Processor processor = storage.processor;
  const bool unsigned_analog = storage.unsigned_analog;
  auto decode = [&](std::uint64_t begin, std::uint64_t end) {
    if (storage.float_storage && processor == Processor::kIntel) {
      DecodeFrames(data, layout, begin, end, take, [](const std::uint8_t* p, float* v) { std::memcpy(v, p, 16); },
                   [](const std::uint8_t* p) { return LoadIntelFloat(p); });
    } else if (storage.float_storage) {
      DecodeFrames(
          data, layout, begin, end, take,
          [processor](const std::uint8_t* p, float* v) {
            for (int i = 0; i < 4; ++i) v[i] = LoadFloat(p + 4 * i, processor);
          },
          [processor](const std::uint8_t* p) { return LoadFloat(p, processor); });
    } else {
      DecodeFrames(
          data, layout, begin, end, take,
          [processor](const std::uint8_t* p, float* v) {
            for (int i = 0; i < 4; ++i) v[i] = LoadI16(p + 2 * i, processor);
          },
          [processor, unsigned_analog](const std::uint8_t* p) {
            return unsigned_analog ? static_cast<float>(LoadU16(p, processor)) : static_cast<float>(LoadI16(p, processor));
          });
    }
  };
  // Large files decode on all cores in contiguous frame ranges (the work cannot throw). From a
  // mapped file each range goes in pieces of about 8 MB: read ahead in one call, decoded, then
  // given back, so the file's pages never add up to a second copy of the take in this process.
  const std::uint64_t frame_bytes = layout.frame_bytes;
  const std::uint64_t threads =
      frames * frame_bytes < (std::uint64_t{64} << 20)
          ? 1
          : std::clamp<std::uint64_t>(static_cast<std::uint64_t>(core::HardwareThreads()), 1, 8);
  const std::uint64_t piece =
      file == nullptr ? frames : std::max<std::uint64_t>(1, (std::uint64_t{8} << 20) / std::max<std::uint64_t>(frame_bytes, 1));
  core::ParallelFor(threads, static_cast<int>(threads), [&](std::size_t t) {
    const std::uint64_t end = frames * (t + 1) / threads;
    for (std::uint64_t begin = frames * t / threads; begin < end; begin += piece) {
      const std::uint64_t stop = std::min(end, begin + piece);
      if (file != nullptr) file->Prefetch(data_start + begin * frame_bytes, (stop - begin) * frame_bytes);
      decode(begin, stop);
      if (file != nullptr) file->Release(data_start + begin * frame_bytes, (stop - begin) * frame_bytes);
    }
  });
}

}  // namespace facecap::io::c3d

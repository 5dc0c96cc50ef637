#pragma once
// The C3D reader's inner loop: frames of points (and the analog samples interleaved with them)
// decoded into a Take's matrices, for each storage and processor, with no dispatch per sample.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>
#ifdef __linux__
#include <sys/mman.h>
#endif

#include "core/io/c3d_internal.h"
#include "core/take.h"

namespace facecap::io {
class MappedFile;
}

namespace facecap::io::c3d {

inline constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Each worker pre-faults the part of the big arrays it is about to write, in one system call:
// in a VM, taking a page fault per 4 KiB costs about as much as the decoding. The reader also asks
// for transparent huge pages over positions and residuals (MADV_HUGEPAGE): reading the 1 GB bench
// file in fresh processes took 0.95–1.8 s with them against 1.73–1.76 s without (2026-12-21; an
// earlier try had seen compaction slow a process's first parse 5×, not seen again).
inline void Prefault(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
  constexpr std::uintptr_t kPage = 4096;
  const auto begin = (reinterpret_cast<std::uintptr_t>(data) + kPage - 1) & ~(kPage - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kPage - 1);
  if (end > begin + 16 * kPage) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_WRITE);
#else
  (void)data;
  (void)bytes;
#endif
}

struct FrameLayout {
  std::uint64_t points, channels, per_frame, frame_bytes, word;
  float coordinate_scale, residual_scale;
  bool analog_identity;  // every channel has scale 1 and offset 0: stored value = sample
  const double* factor;
  const double* offset;
  float* const* analog_out;
};

// One stored point: its coordinates scaled, and its fourth word as the 16-bit word it stands for.
// W is the same 16-bit word in both storages (in float files a float whose integer value's low 16
// bits are the word). Only a word negative as int16 marks a missing sample (the standard): −1 in
// int16 files, 65535.0 = 0xFFFF (QTM's placeholder, at x = y = z = 0) or any negative float in
// float files. (0,0,0) with a non-negative word is a real position. The decoder and the counter
// (CountPresentFrames) both judge a sample by this one rule.
struct StoredPoint {
  float x, y, z;
  std::uint32_t word;  // low byte: residual in scale units; bits 8–14: camera mask
  bool missing;
};
inline StoredPoint ReadStoredPoint(const float v[4], float coordinate_scale) {
  const float w = v[3];
  StoredPoint point{v[0] * coordinate_scale, v[1] * coordinate_scale, v[2] * coordinate_scale,
                    w >= 0.0f ? static_cast<std::uint32_t>(std::min(w, 4294967040.0f)) & 0xffffu : 0x8000u, false};
  point.missing = (point.word & 0x8000u) != 0 || std::isnan(point.x + point.y + point.z);
  return point;
}

// Decodes frames [begin, end). `load_point` gives a point's 4 words as floats (int16 values are
// exact in float), `load_analog` one analog word; both are inlined per storage and processor, so
// the inner loops carry no dispatch.
template <typename LoadPoint, typename LoadAnalog>
void DecodeFrames(const std::uint8_t* data, const FrameLayout& l, std::uint64_t begin, std::uint64_t end,
                  core::Take& take, LoadPoint load_point, LoadAnalog load_analog) {
  const std::uint64_t markers = l.points;
  Prefault(take.positions.data() + begin * 3 * markers, (end - begin) * 3 * markers * sizeof(float));
  Prefault(take.residuals.data() + begin * markers, (end - begin) * markers * sizeof(float));
  Prefault(take.camera_masks.data() + begin * markers, (end - begin) * markers);
  Prefault(take.flags.data() + begin * markers, (end - begin) * markers);
  for (std::uint64_t f = begin; f < end; ++f) {
    const std::uint8_t* src = data + f * l.frame_bytes;
    float* position = take.positions.data() + f * 3 * markers;
    float* residual = take.residuals.data() + f * markers;
    std::uint8_t* mask = take.camera_masks.data() + f * markers;
    std::uint8_t* flag = take.flags.data() + f * markers;
    for (std::uint64_t m = 0; m < markers; ++m) {
      float v[4];
      load_point(src + 4 * l.word * m, v);
      const StoredPoint point = ReadStoredPoint(v, l.coordinate_scale);
      if (point.missing) [[unlikely]] {
        position[3 * m] = position[3 * m + 1] = position[3 * m + 2] = kNaN;
        residual[m] = -1.0f;
        mask[m] = 0;
        flag[m] = 0;
        continue;
      }
      position[3 * m] = point.x;
      position[3 * m + 1] = point.y;
      position[3 * m + 2] = point.z;
      residual[m] = static_cast<float>(point.word & 0xff) * l.residual_scale;
      mask[m] = static_cast<std::uint8_t>((point.word >> 8) & 0x7f);
      flag[m] = core::kMeasured;
    }
    const std::uint8_t* analog = src + 4 * l.word * markers;
    for (std::uint64_t s = 0; s < l.per_frame; ++s) {
      const std::uint64_t sample = f * l.per_frame + s;
      for (std::uint64_t c = 0; c < l.channels; ++c) {
        const float raw = load_analog(analog + l.word * (s * l.channels + c));
        l.analog_out[c][sample] =
            l.analog_identity ? raw : static_cast<float>((static_cast<double>(raw) - l.offset[c]) * l.factor[c]);
      }
    }
  }
}

// Counts, per marker, the samples of frames [begin, end) that DecodeFrames would give as present,
// adding to `present` (one counter per marker); reads only the points.
template <typename LoadPoint>
void CountPresentFrames(const std::uint8_t* data, const FrameLayout& l, std::uint64_t begin, std::uint64_t end,
                        std::int64_t* present, LoadPoint load_point) {
  for (std::uint64_t f = begin; f < end; ++f) {
    const std::uint8_t* src = data + f * l.frame_bytes;
    for (std::uint64_t m = 0; m < l.points; ++m) {
      float v[4];
      load_point(src + 4 * l.word * m, v);
      present[m] += ReadStoredPoint(v, l.coordinate_scale).missing ? 0 : 1;
    }
  }
}

// How the data section is stored.
struct Storage {
  bool float_storage = false;
  bool unsigned_analog = false;  // int16 analog values are unsigned (ANALOG:FORMAT UNSIGNED)
  Processor processor = Processor::kIntel;
};

// Decodes frames [0, frames) of the data section at `file_bytes + data_start` into `take` (sized by
// the caller). With `file` (which holds `file_bytes`), reads ahead and gives back decoded pages.
void DecodeAllFrames(const std::uint8_t* file_bytes, std::uint64_t data_start, const FrameLayout& layout,
                     std::uint64_t frames, const Storage& storage, const MappedFile* file, core::Take& take);
// The present samples per marker of frames [0, frames), as DecodeAllFrames would give them, without
// a take: reads the points only (a summary of a gigabyte file allocates nothing of its size).
std::vector<std::int64_t> CountPresentSamples(const std::uint8_t* file_bytes, std::uint64_t data_start,
                                              const FrameLayout& layout, std::uint64_t frames,
                                              const Storage& storage, const MappedFile* file);

}  // namespace facecap::io::c3d

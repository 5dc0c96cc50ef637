#pragma once
// C3D (www.c3d.org): the biomechanics standard for 3D points and analog data.
//
// Reading follows the header and parameter pointers wherever they point; decodes Intel, DEC (VAX
// float) and MIPS (big-endian) files in int16 or float storage; decodes residuals and camera masks
// from the 4th word of every point in both storages; scales analog as (raw − OFFSET) × GEN_SCALE ×
// SCALE; reads POINT:LABELS2…, TRIAL:ACTUAL_START/END_FIELD and POINT:LONG_FRAMES for more than
// 65 535 frames, header and EVENT-group events; keeps groups it does not interpret in
// Take::extra_groups. Writing produces Intel files that follow the standard to the letter.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

#include "core/take.h"

namespace facecap::io {

struct C3dWriteOptions {
  enum class Storage { kFloat, kInt16 };
  Storage storage = Storage::kFloat;
  // int16 storage only: POINT:SCALE in mm per count; 0 = choose from the data's largest coordinate.
  double point_scale = 0.0;
  // Checks the rules above; throws OptionsError naming the field.
  void Check() const;
};

// True when the bytes look like a C3D header (parameter-block pointer and the 0x50 key).
bool SniffC3d(std::span<const std::uint8_t> head);

// Throws FormatError (file, byte offset, what was expected) or IoError.
core::Take ReadC3d(const std::filesystem::path& path);
core::Take ParseC3d(std::span<const std::uint8_t> bytes, const std::string& source_name);

// Throws IoError; the file is written atomically.
void WriteC3d(const core::Take& take, const std::filesystem::path& path, const C3dWriteOptions& options = {});
std::string SerializeC3d(const core::Take& take, const C3dWriteOptions& options = {});

}  // namespace facecap::io

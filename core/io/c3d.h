#pragma once
// C3D (www.c3d.org): the biomechanics standard for 3D points and analog data.
//
// Reading follows the header and parameter pointers wherever they point; decodes Intel, DEC (VAX
// float) and MIPS (big-endian) files in int16 or float storage; decodes residuals and camera masks
// from the 4th word of every point in both storages; scales analog as (raw − OFFSET) × GEN_SCALE ×
// SCALE; reads POINT:LABELS2…, TRIAL:ACTUAL_START/END_FIELD and POINT:LONG_FRAMES for more than
// 65 535 frames, header and EVENT-group events; keeps groups it does not interpret in
// Take::extra_groups. Writing produces Intel files that follow the standard to the letter.
//
// Contracts (reader and writer agree on each):
// - Samples: the 4th word W is a 16-bit word in both storages; in float files it is stored as a
//   float whose integer value (its low 16 bits) is that word. Only a word that is negative as int16
//   marks a missing sample (NaN position, residual −1, flags 0): −1 in int16 files, and 65535.0
//   (0xFFFF) — QTM's placeholder, written with x = y = z = 0 — or any negative float in float files.
//   (0, 0, 0) with a non-negative word is a real position. Otherwise flags = kMeasured, camera mask
//   = W bits 8–14, residual = (W & 0xff) × |POINT:SCALE| mm. C3D cannot say "filled" or "edited":
//   such samples read back as kMeasured.
// - Frames: the count is decided from header words 4/5, POINT:FRAMES (65535 = "at least"),
//   POINT:LONG_FRAMES, TRIAL:ACTUAL_START/END_FIELD and the data's length (c3d_frame_count.h): the
//   largest declared count the data hold, or the data's length when only a lower bound is declared.
//   A file that ends early gives its complete frames and is marked truncated. Disagreements are
//   warnings (C3dReadResult::warnings). take.first_frame is the file's 1-based number of row 0
//   (header word 4, or TRIAL:ACTUAL_START_FIELD when the header saturates at 65535).
// - Events: C3D EVENT:TIMES (and header event times) count from the capture's frame 1;
//   Event::time_s counts from the take's first frame, so the reader subtracts and the writer adds
//   (first_frame − 1) / rate_hz. The EVENT group is preferred; the header's 18 slots are the
//   fallback (4-character labels). The writer fills both (the header with the first 18).
// - Analog: AnalogChannel::scale = GEN_SCALE × SCALE[i], offset = OFFSET[i] (unsigned for
//   ANALOG:FORMAT UNSIGNED, in float files too). The writer keeps a channel's scale/offset when they
//   reproduce every sample (bit-exactly in float storage, as whole counts in int16 storage), so
//   C3D → C3D round trips are exact; otherwise float storage stores physical values (scale 1, offset
//   0) and int16 storage spans the channel's range with 32000 counts. Float storage writes FORMAT
//   UNSIGNED when a kept offset needs it (above 32767; channels with negative offsets then store
//   physical values), int16 storage shifts such ranges into signed counts and writes SIGNED.
// - Metadata: c3d.processor, c3d.storage, c3d.point_scale, c3d.analog_format (read-only facts),
//   and manufacturer.<name> for MANUFACTURER's text parameters (written back). A take that carries
//   c3d.point_scale has it reused as the residual scale (float) or coordinate scale (int16) when it
//   fits, so C3D → C3D keeps residual bytes and int16 counts exactly; an int16 source's scale also
//   serves as the residual scale of a float file, so int16 → float keeps residuals exact.
// - Uninterpreted parameters of interpreted groups (POINT:X_SCREEN, ANALOG:GAIN, MANUFACTURER:VERSION…)
//   travel in extra_groups under their group's name and are written back into that group.
// - Damaged files: the parameter record chain is followed past the declared block count but ends
//   where it would run into the data (header word 9); an unusable POINT:DATA_START (e.g. 0) falls back
//   to header word 9; a record whose offset points into its own description has the description cut
//   there, one whose data reach into the next record is dropped, as is a parameter of an undefined
//   group. Each such repair is reported (ParseC3dWithRepairs) and logged as a warning (ReadC3d,
//   ParseC3d), so a user knows the file is damaged. Anything else that does not add up (a record
//   running off the end, a negative record offset, unknown parameter type or processor, a data start
//   outside the file) is a FormatError naming the file and byte.
// - Storage is bounded by the file: nothing is allocated before the bytes it describes are known to
//   be there. Counts from parameters obey the same rule as header words: POINT:USED and ANALOG:USED
//   (also when stored as floats) must be whole numbers from 0 to 65535, and a frame that holds no
//   data (no points, no analog values) is believed at most 65535 times, since no byte of the file
//   backs it. So a take read from N bytes holds O(N) samples plus at most 65535 names per list.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/take.h"

namespace facecap::io {

struct C3dWriteOptions {
  enum class Storage { kFloat, kInt16 };
  Storage storage = Storage::kFloat;
  // int16 storage only: POINT:SCALE in mm per count; 0 = the take's own C3D scale when the data fit
  // it, else chosen so the largest coordinate maps to 32000 counts. (Float storage sets |POINT:SCALE|
  // to span the largest residual in 255 steps, as it only scales W's residual byte there.)
  double point_scale = 0.0;
  // WriteC3d encodes the data section this many bytes (whole frames, at least one) at a time: what
  // writing a file holds beside the take, however long the take.
  std::size_t chunk_bytes = std::size_t{4} << 20;
  // Checks the rules above; throws OptionsError naming the field.
  void Check() const;
};

// True when the bytes look like a C3D header (parameter-block pointer and the 0x50 key).
bool SniffC3d(std::span<const std::uint8_t> head);

// A take and what the reader had to repair to read it: one sentence per repair, naming the byte
// or parameter; empty for a file that follows the standard. `warnings`: frame counts that disagree
// and files that end early, with the numbers ("truncated file: header words 4 and 5 say 1149
// frames, but the file holds 29 complete frames …"); `truncated` when the file ends before the
// frames it declares (its complete frames were read).
struct C3dReadResult {
  core::Take take;
  std::vector<std::string> repairs;
  std::vector<std::string> warnings;
  bool truncated = false;
};

// What a summary read counts instead of decoding the samples.
struct C3dSampleCounts {
  std::int64_t frames = 0;                       // the rows a full read gives
  std::vector<std::int64_t> present_per_marker;  // its present samples, per marker
  // As Take::PresentFraction of the full read's take (0 without samples).
  double PresentFraction() const;
};

// A C3D file described without its samples: `read.take` is what ReadC3dWithRepairs gives but with
// no rows and analog channels without samples (names, rates, events, groups, metadata kept), and
// `samples` counts what the full read would hold. It reads only the points' fourth words and
// allocates nothing of the file's size: `facecap info` of a gigabyte take costs the file's pages,
// not the take's first touch of fresh memory (bench_c3d BM_InfoC3dFile vs BM_ReadC3dFile).
struct C3dSummary {
  C3dReadResult read;
  C3dSampleCounts samples;
};
C3dSummary SummariseC3d(const std::filesystem::path& path);
C3dSummary SummariseC3d(std::span<const std::uint8_t> bytes, const std::string& source_name);

// Throw FormatError (file, byte offset, what was expected) or IoError. ReadC3d* read straight from
// the file's pages (memory-mapped; a copy only where the file cannot be mapped), so a file of N
// bytes costs about the take's own memory, not N more.
C3dReadResult ReadC3dWithRepairs(const std::filesystem::path& path);
C3dReadResult ParseC3dWithRepairs(std::span<const std::uint8_t> bytes, const std::string& source_name);
// As above, logging each repair as a warning "<file>: damaged C3D repaired on reading: <repair>" and
// each warning as "<file>: C3D: <warning>".
core::Take ReadC3d(const std::filesystem::path& path);
core::Take ParseC3d(std::span<const std::uint8_t> bytes, const std::string& source_name);
// Those log lines for a result of ReadC3dWithRepairs (`facecap info` shows them in its output too).
void LogC3dRepairs(const std::string& source_name, const C3dReadResult& result);

// Throws OptionsError (bad options), Error when the take cannot be stored as C3D (analog rate not
// a whole multiple of the frame rate, channels of different rates or lengths, more than 65535
// markers, first_frame < 1, rate_hz <= 0, coordinates that do not fit int16 at a fixed
// point_scale, more than 255 events, more than 65535 frames with no markers and no analog) or
// IoError; the file is written atomically.
void WriteC3d(const core::Take& take, const std::filesystem::path& path, const C3dWriteOptions& options = {});
std::string SerializeC3d(const core::Take& take, const C3dWriteOptions& options = {});

}  // namespace facecap::io

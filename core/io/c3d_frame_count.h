#pragma once
// How many frames a C3D file holds, decided from everything that says so: header words 4 and 5,
// POINT:FRAMES (with its 65535 overflow convention), POINT:LONG_FRAMES, TRIAL:ACTUAL_START_FIELD /
// ACTUAL_END_FIELD, and the length of the data itself. Writers get each of these wrong somewhere
// (a header last frame left stale after trimming, POINT:FRAMES stuck at 65535 with no TRIAL group,
// a file cut short in transfer), so no single one is trusted:
//
// - Declared counts are the header's (when not saturated at 65535), TRIAL's, LONG_FRAMES and
//   POINT:FRAMES (below 65535). A saturated header or POINT:FRAMES = 65535 only says "at least"
//   (65535 − first + 1, or 65535); declared counts below that bound are ignored (a header last
//   frame that wrapped past 65535).
// - The count read is the largest declared count the data hold (in preference one not reaching into
//   the zero padding of the last 512-byte block); with only a lower bound, the data's length (without
//   that padding) decides. When every declared count is more than the data hold, the file is
//   truncated: its complete frames are read and it is marked so.
// - Every disagreement is a warning naming the numbers; the reader never fails over the count
//   (except for frames that hold no data at all, which nothing in the file can back).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace facecap::io::c3d {

struct FrameEvidence {
  std::uint64_t header_first = 0, header_last = 0;  // header words 4 and 5
  std::optional<std::uint64_t> point_frames, long_frames, trial_start, trial_end;
  std::uint64_t point_frames_at = 0, long_frames_at = 0, trial_at = 0;  // bytes of their data
  // The data: bytes per frame (0 when a frame holds nothing), where they start, the file's size,
  // the whole frames between the data start and the end of the file, and how many of the last of
  // those lie in the final 512-byte block and are all zero (a block's padding, not frames).
  std::uint64_t frame_bytes = 0, data_start = 0, file_size = 0;
  std::uint64_t whole_frames = 0, padding_frames = 0;
};

struct FrameDecision {
  std::uint64_t count = 0;
  std::uint64_t first_frame = 1;  // the file's number of row 0 (header word 4, or TRIAL's start)
  bool truncated = false;         // the file ends before the frames it declares
  std::string source;             // what gave the count ("header words 4 and 5", …), for messages
  std::uint64_t at = 0;           // the byte where that evidence is, for messages
  std::vector<std::string> warnings;
};

FrameDecision DecideFrameCount(const FrameEvidence& evidence);

}  // namespace facecap::io::c3d

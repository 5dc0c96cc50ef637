#pragma once
// The audio a take recorded beside its markers, assembled from the journal's AUDI records:
// blocks placed by their running sample counters (so samples the source lost become silence of
// the right length, and time stays right), and where the take's first marker frame lies in that
// audio by the host clock that stamped both.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/audio/audio_source.h"
#include "acquisition/frame.h"
#include "core/audio_track.h"

namespace facecap::acq {

struct TakeAudioOptions {
  // Holes between blocks (samples the source reported lost) are filled with silence up to this
  // much in all; the audio ends at a hole that would exceed it (a wild counter jump must not
  // allocate without bound). Seconds, >= 0.
  double max_silence_s = 60.0;
  void Check() const;  // throws OptionsError naming the field
};

struct TakeAudio {
  core::AudioTrack audio;           // sample 0 = the first block's first sample
  std::int64_t silent_samples = 0;  // filled in for lost samples
  std::int64_t dropped_blocks = 0;  // blocks after a hole too large, or out of order (kept in the journal)
  // Where the take's first marker frame (by arrival on the host clock) lies in `audio`, seconds
  // from sample 0; nullopt without frames or host stamps.
  std::optional<double> frame0_offset_s;
  std::vector<std::string> warnings;
};

// Assembles the audio of `blocks` (journal order) at `format`. `first_frame` is the take's row-0
// frame (for frame0_offset_s). Returns an empty track when there are no blocks.
TakeAudio AssembleTakeAudio(const std::vector<AudioBlock>& blocks, const AudioFormat& format, const Frame* first_frame,
                            const TakeAudioOptions& options = {});

}  // namespace facecap::acq

#pragma once
// A recording's sync channel as prep's sync scans read it (the sync stage's fit, `facecap audio
// import`). Internal to prep's sync.
#include <vector>

#include "core/io/audio_stream.h"
#include "prep/sync_detect.h"

namespace facecap::prep {

// The sync channel (0-based, < recording.channel_count()) of `recording`: viewed in place in the
// file's stored samples where it is uncompressed WAV (mapped: no copy, no float; an hour of stereo
// PCM 16 is 0.7 GB, which the page cache holds anyway), else decoded block by block into
// `decoded`, one channel of float (FLAC and other encodings). The view lives as long as both.
// Throws what AudioReader throws (a file that decodes past its budget, a map that fails).
ChannelView ViewSyncChannel(const io::AudioReader& recording, int channel, std::vector<float>& decoded);

}  // namespace facecap::prep

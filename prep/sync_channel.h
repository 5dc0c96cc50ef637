#pragma once
// A recording's sync channel as prep's sync scans read it (the sync stage's fit, `facecap audio
// import`). Internal to prep's sync.
#include <memory>

#include "core/io/audio_stream.h"
#include "prep/sync_detect.h"

namespace facecap::prep {

// The sync channel (0-based, < recording.channel_count()) of `recording`, which must outlive it.
// Uncompressed WAV (PCM 16/24, float) is read where it is stored, window by window, with pread
// into buffers that are reused (no map, no copy of the file: on this project's virtual machines
// every freshly mapped page costs a hypervisor exit, ~0.5 s per GB; reading costs ~0.2 s per GB).
// Other files (FLAC …) are decoded once into one channel of float held by the source. Throws what
// AudioReader throws.
std::unique_ptr<ChannelSource> OpenSyncChannel(const io::AudioReader& recording, int channel);

}  // namespace facecap::prep

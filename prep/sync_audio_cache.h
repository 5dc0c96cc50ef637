#pragma once
// The sync stage's audio: the most recently read recording stays in memory, so the fit over a
// session and the per-take cuts of one session-long file read it once (an hour of session audio
// is ~1 GB). Internal to prep's sync (sync_stage.cpp, sync_cut.cpp).
#include <filesystem>
#include <memory>

#include "core/audio_track.h"

namespace facecap::prep {

// The audio of `path`, read again only when another file is asked for or this one changed on
// disk. Thread-safe. Throws what io::ReadAudio throws.
std::shared_ptr<const core::AudioTrack> CachedSyncAudio(const std::filesystem::path& path);

}  // namespace facecap::prep

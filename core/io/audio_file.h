#pragma once
// WAV and FLAC (any channel count and rate) through libsndfile.
#include <cstdint>
#include <filesystem>
#include <span>

#include "core/audio_track.h"

namespace facecap::io {

bool SniffAudio(std::span<const std::uint8_t> head);

// Throws FormatError naming the file and libsndfile's reason, or IoError.
core::AudioTrack ReadAudio(const std::filesystem::path& path);

enum class AudioEncoding { kPcm16, kPcm24, kFloat32 };
// Container from the extension (.wav or .flac; FLAC stores PCM 16 or 24 only). Written atomically.
// `durable = false` skips the fsync, as WriteFileAtomically's.
void WriteAudio(const core::AudioTrack& audio, const std::filesystem::path& path,
                AudioEncoding encoding = AudioEncoding::kPcm16, bool durable = true);

}  // namespace facecap::io

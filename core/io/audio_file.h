#pragma once
// WAV and FLAC (any channel count and rate) through libsndfile.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

#include "core/audio_track.h"

namespace facecap::io {

bool SniffAudio(std::span<const std::uint8_t> head);

// What an audio file may claim and decode to. A header is checked before any sample is decoded,
// and decoding grows storage only as samples arrive, so memory follows what the file really
// holds. FLAC stores silence in a few bytes per 4096 samples, so neither a declared length nor the
// file size alone proves anything: decoded samples (frames × channels) are believed up to
// kMaxAudioSamplesPerByte per byte of the file, and always up to kAudioSampleAllowance (64 MiB of
// float: six minutes of 48 kHz mono even in a file of digital silence). Real audio stays far below:
// FLAC of speech holds 1–3 samples per byte, ADPCM 2, GSM 6.10 5.
inline constexpr int kMaxAudioChannels = 1024;
inline constexpr int kMaxAudioRateHz = 1'000'000;
inline constexpr std::int64_t kMaxAudioSamplesPerByte = 16;
inline constexpr std::int64_t kAudioSampleAllowance = std::int64_t{1} << 24;
// The most samples (frames × channels) a file of `file_bytes` may decode to.
std::int64_t AudioSampleBudget(std::uint64_t file_bytes);

// Throws FormatError naming the file and what broke the rules above (channels, rate, a declared
// or decoded length beyond the budget) or libsndfile's reason; IoError when it cannot be opened
// or is not a regular file.
core::AudioTrack ReadAudio(const std::filesystem::path& path);
// The same from bytes in memory (`source_name` names them in errors).
core::AudioTrack ParseAudio(std::span<const std::uint8_t> bytes, const std::string& source_name);

enum class AudioEncoding { kPcm16, kPcm24, kFloat32 };
// Container from the extension (.wav or .flac; FLAC stores PCM 16 or 24 only). Written atomically.
// `durable = false` skips the fsync, as WriteFileAtomically's.
void WriteAudio(const core::AudioTrack& audio, const std::filesystem::path& path,
                AudioEncoding encoding = AudioEncoding::kPcm16, bool durable = true);

}  // namespace facecap::io

#pragma once
// The byte-level records of the take journal (format in journal.h): the FRAM / EVNT / AUDI
// payloads over core/io/byte_codec.h's little-endian encoding and bounds-checked cursor. Internal to the recorder;
// journal.cpp frames the records and owns the file.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "acquisition/audio/audio_source.h"
#include "acquisition/frame.h"
#include "acquisition/marker_source.h"
#include "acquisition/recorder/journal.h"  // Crc32c
#include "core/error.h"
#include "core/io/byte_codec.h"

namespace facecap::acq::journal_records {

inline constexpr std::uint32_t kTypeFrame = 0x4D415246;   // "FRAM"
inline constexpr std::uint32_t kTypeEvent = 0x544E5645;   // "EVNT"
inline constexpr std::uint32_t kTypeAudio = 0x49445541;   // "AUDI"
inline constexpr std::uint32_t kTypeClosed = 0x534F4C43;  // "CLOS"
inline constexpr std::uint32_t kTypeHeader = 0x44414548;  // "HEAD": a copy of the header's JSON
inline constexpr char kMagic[8] = {'F', 'C', 'J', 'R', 'N', 'L', '\r', '\n'};
inline constexpr std::uint32_t kVersion = 1;
inline constexpr std::size_t kHeaderFixed = 16;  // magic, version, JSON length
inline constexpr std::size_t kRecordOverhead = 12;        // type, length, CRC
inline constexpr std::size_t kClosedRecordBytes = kRecordOverhead + 16;
// More channels than any audio interface has: a larger count in a record is corruption.
inline constexpr std::uint32_t kMaxAudioChannels = 256;

// The encoding is core/io/byte_codec.h's, named here as the record code uses it.
using io::GetU32;
using io::PutCount;
using io::PutF32;
using io::PutFloats;
using io::PutU32;
using io::PutU64;
using Cursor = io::ByteCursor;

void EncodeFrame(const Frame& frame, std::string& out);
bool DecodeFrame(std::string_view payload, Frame& frame);
void EncodeEvent(const SourceEvent& event, std::string& out);
bool DecodeEvent(std::string_view payload, SourceEvent& event);
// AUDI payload: u64 first_sample, i64 host_ns, u32 channels, u32 F, F × channels f32 (interleaved).
void EncodeAudio(const AudioBlock& block, std::string& out);
bool DecodeAudio(std::string_view payload, AudioBlock& block);

// Appends type, length, payload (written by `encode` in place) and the CRC-32C of all three.
template <typename Encode>
void AppendRecord(std::string& out, std::uint32_t type, std::uint32_t max_payload, Encode&& encode) {
  const std::size_t start = out.size();
  PutU32(out, type);
  PutU32(out, 0);
  encode(out);
  const std::size_t length = out.size() - start - 8;
  FACECAP_CHECK(length <= max_payload);
  const auto l = static_cast<std::uint32_t>(length);
  for (int i = 0; i < 4; ++i) out[start + 4 + static_cast<std::size_t>(i)] = static_cast<char>(l >> (8 * i));
  PutU32(out, Crc32c(std::string_view(out).substr(start)));
}

}  // namespace facecap::acq::journal_records

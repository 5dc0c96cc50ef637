#pragma once
// One registry of file formats. Reading detects the format from the content first (magic bytes,
// header keys) and the extension second, so a misnamed file still opens; writing picks the format
// from the extension.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "core/annotation.h"
#include "core/audio_track.h"
#include "core/fap_sequence.h"
#include "core/take.h"

namespace facecap::io {

enum class DataKind { kMarkers, kLabels, kAudio, kFap };
const char* ToString(DataKind kind);

struct FormatInfo {
  std::string_view id;           // stable short name: "c3d", "qtm-tsv", "trc", "textgrid", …
  std::string_view description;  // for `facecap formats` and error messages
  DataKind kind;
  std::vector<std::string_view> extensions;  // lower case, with the dot
  bool (*sniff)(std::span<const std::uint8_t> head);
};

// Every format facecap reads and writes, in sniffing order.
const std::vector<FormatInfo>& Formats();

// Content sniffing over the first bytes, then the extension. Throws FormatError listing the
// known formats when neither matches, IoError when the file cannot be read.
const FormatInfo& DetectFormat(const std::filesystem::path& path);
// Format for writing `path`, by extension (case-insensitive). Throws Error listing the
// extensions of `kind` when none matches.
const FormatInfo& FormatForWriting(const std::filesystem::path& path, DataKind kind);

// Kind-checked reading and writing through the registry. Reading a file of another kind throws
// Error("<file> holds labels, not markers").
core::Take ReadTake(const std::filesystem::path& path);
void WriteTake(const core::Take& take, const std::filesystem::path& path);
core::Annotation ReadAnnotation(const std::filesystem::path& path);
void WriteAnnotation(const core::Annotation& annotation, const std::filesystem::path& path);

}  // namespace facecap::io

#pragma once
// Praat TextGrid in its three text forms (long, short, chronological), tokenised as Praat does
// (free layout, quoted strings with "" escapes, <exists>, ! comments), in UTF-8 or UTF-16 LE/BE
// with a BOM, LF or CRLF.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "core/annotation.h"

namespace facecap::io {

enum class TextGridStyle { kLong, kShort, kChronological };

bool SniffTextGrid(std::span<const std::uint8_t> head);

core::Annotation ReadTextGrid(const std::filesystem::path& path);
// `bytes` may be in any supported encoding; decoding is part of parsing.
core::Annotation ParseTextGrid(std::string_view bytes, const std::string& source_name);

// Written in UTF-8 (no BOM) when every label is ASCII; with non-ASCII labels as UTF-16 BE with a
// BOM, as Praat itself does. Gaps between intervals are filled with empty intervals (Praat needs
// a tier to be covered).
void WriteTextGrid(const core::Annotation& annotation, const std::filesystem::path& path,
                   TextGridStyle style = TextGridStyle::kLong);
std::string SerializeTextGrid(const core::Annotation& annotation, TextGridStyle style = TextGridStyle::kLong);

}  // namespace facecap::io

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
// `bytes` may be in any supported encoding; decoding is part of parsing (see text_encoding.h:
// BOMs, BOM-less UTF-16, and ISO 8859-1 when the bytes are not UTF-8, as Praat does). Throws
// FormatError naming `source_name` and the line ("expected a number for the xmax of interval 3
// of tier 1 ("phones"), found the end of the file"). Undefined/infinite times, reversed or
// overlapping intervals and unsorted points are errors; overlaps up to 1 ns are closed (see
// textgrid_tiers.h). Tier and grid domains are widened to hold their entries; what follows the
// last tier is ignored, as Praat does.
core::Annotation ParseTextGrid(std::string_view bytes, const std::string& source_name);

// Byte for byte what Praat 6.3 writes in each style (numbers as Praat's %.15g/%.16g/%.17g, so -0
// stays "-0"). Throws Error for an annotation that breaks the tier rules or has non-finite times.
// Written in UTF-8 (no BOM) when every label is ASCII; with non-ASCII labels as UTF-16 BE with a
// BOM, as Praat itself does. Gaps between intervals are filled with empty intervals (Praat needs
// a tier to be covered).
void WriteTextGrid(const core::Annotation& annotation, const std::filesystem::path& path,
                   TextGridStyle style = TextGridStyle::kLong);
std::string SerializeTextGrid(const core::Annotation& annotation, TextGridStyle style = TextGridStyle::kLong);

}  // namespace facecap::io

#pragma once
// Text decoding for label files: files written on other systems arrive as UTF-8 (with or without a
// BOM), UTF-16 LE/BE (Praat writes non-ASCII TextGrids as UTF-16 BE with a BOM) or, from old
// tools, ISO 8859-1. Everything inside facecap is UTF-8.
#include <string>
#include <string_view>

namespace facecap::io {

enum class TextEncoding { kUtf8, kUtf8WithBom, kUtf16Le, kUtf16Be, kLatin1 };

const char* ToString(TextEncoding encoding);

// Decodes a whole text file to UTF-8. Detection: a BOM (UTF-8, UTF-16 LE/BE) wins; without one,
// a NUL byte in the first or second of the first two positions means BOM-less UTF-16 BE/LE;
// otherwise the bytes are UTF-8 when valid, else ISO 8859-1 (Praat's own fallback, so old
// Windows-written files still open). Throws FormatError (byte offset) for an odd UTF-16 byte
// count or an unpaired surrogate. `encoding`, when given, receives what was detected.
std::string DecodeText(std::string_view bytes, const std::string& source_name,
                       TextEncoding* encoding = nullptr);

bool IsValidUtf8(std::string_view text);
// Every byte as the ISO 8859-1 character of that code.
std::string Latin1ToUtf8(std::string_view bytes);

// UTF-8 → UTF-16 (optionally with a BOM). Throws Error when `utf8` is not valid UTF-8.
std::string EncodeUtf16Be(std::string_view utf8, bool with_bom);
std::string EncodeUtf16Le(std::string_view utf8, bool with_bom);

// Replaces CRLF and lone CR by LF, as Praat does when it reads a text file.
std::string NormalizeNewlines(std::string text);

}  // namespace facecap::io

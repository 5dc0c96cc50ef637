#include "core/io/text_encoding.h"

#include <cstdint>

#include "core/error.h"

namespace facecap::io {
namespace {

void AppendUtf8(std::string& out, char32_t code_point) {
  if (code_point < 0x80) {
    out.push_back(static_cast<char>(code_point));
  } else if (code_point < 0x800) {
    out.push_back(static_cast<char>(0xC0 | (code_point >> 6)));
    out.push_back(static_cast<char>(0x80 | (code_point & 0x3F)));
  } else if (code_point < 0x10000) {
    out.push_back(static_cast<char>(0xE0 | (code_point >> 12)));
    out.push_back(static_cast<char>(0x80 | ((code_point >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (code_point & 0x3F)));
  } else {
    out.push_back(static_cast<char>(0xF0 | (code_point >> 18)));
    out.push_back(static_cast<char>(0x80 | ((code_point >> 12) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | ((code_point >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (code_point & 0x3F)));
  }
}

// Decodes one UTF-8 sequence at `i` (advancing it); false for an ill-formed sequence (overlong
// forms, surrogates and values above U+10FFFF included, per RFC 3629).
bool NextUtf8(std::string_view text, std::size_t& i, char32_t& code_point) {
  const auto byte = [&](std::size_t k) { return static_cast<std::uint8_t>(text[k]); };
  const std::uint8_t lead = byte(i);
  std::size_t length = 0;
  char32_t min = 0;
  if (lead < 0x80) {
    code_point = lead;
    ++i;
    return true;
  } else if ((lead & 0xE0) == 0xC0) {
    length = 2, code_point = lead & 0x1F, min = 0x80;
  } else if ((lead & 0xF0) == 0xE0) {
    length = 3, code_point = lead & 0x0F, min = 0x800;
  } else if ((lead & 0xF8) == 0xF0) {
    length = 4, code_point = lead & 0x07, min = 0x10000;
  } else {
    return false;
  }
  if (i + length > text.size()) return false;
  for (std::size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return false;
    code_point = (code_point << 6) | (byte(i + k) & 0x3F);
  }
  if (code_point < min || code_point > 0x10FFFF || (code_point >= 0xD800 && code_point <= 0xDFFF)) return false;
  i += length;
  return true;
}

std::string DecodeUtf16(std::string_view bytes, std::size_t offset, bool big_endian, const std::string& source) {
  if ((bytes.size() - offset) % 2 != 0)
    throw FormatError::AtByte(source, bytes.size() - 1,
                              "a whole number of UTF-16 code units (the file ends in half of one; truncated?)");
  std::string out;
  out.reserve((bytes.size() - offset) / 2);
  const auto unit = [&](std::size_t k) -> char32_t {
    const auto a = static_cast<std::uint8_t>(bytes[k]), b = static_cast<std::uint8_t>(bytes[k + 1]);
    return big_endian ? (char32_t(a) << 8 | b) : (char32_t(b) << 8 | a);
  };
  for (std::size_t k = offset; k < bytes.size(); k += 2) {
    char32_t code_point = unit(k);
    if (code_point >= 0xD800 && code_point <= 0xDBFF) {
      if (k + 4 > bytes.size() || unit(k + 2) < 0xDC00 || unit(k + 2) > 0xDFFF)
        throw FormatError::AtByte(source, k, "valid UTF-16: a high surrogate without its low surrogate");
      code_point = 0x10000 + ((code_point - 0xD800) << 10) + (unit(k + 2) - 0xDC00);
      k += 2;
    } else if (code_point >= 0xDC00 && code_point <= 0xDFFF) {
      throw FormatError::AtByte(source, k, "valid UTF-16: a low surrogate without a high surrogate before it");
    }
    AppendUtf8(out, code_point);
  }
  return out;
}

std::string EncodeUtf16(std::string_view utf8, bool with_bom, bool big_endian) {
  std::string out;
  out.reserve(utf8.size() * 2 + 2);
  const auto put = [&](char32_t unit) {
    const char high = static_cast<char>(unit >> 8), low = static_cast<char>(unit & 0xFF);
    if (big_endian) out += {high, low};
    else out += {low, high};
  };
  if (with_bom) put(0xFEFF);
  std::size_t i = 0;
  char32_t code_point = 0;
  while (i < utf8.size()) {
    if (!NextUtf8(utf8, i, code_point))
      throw Error("text to be written as UTF-16 is not valid UTF-8 (byte " + std::to_string(i) + ")");
    if (code_point >= 0x10000) {
      put(0xD800 + ((code_point - 0x10000) >> 10));
      put(0xDC00 + ((code_point - 0x10000) & 0x3FF));
    } else {
      put(code_point);
    }
  }
  return out;
}

}  // namespace

const char* ToString(TextEncoding encoding) {
  switch (encoding) {
    case TextEncoding::kUtf8: return "UTF-8";
    case TextEncoding::kUtf8WithBom: return "UTF-8 with BOM";
    case TextEncoding::kUtf16Le: return "UTF-16 LE";
    case TextEncoding::kUtf16Be: return "UTF-16 BE";
    case TextEncoding::kLatin1: return "ISO 8859-1";
  }
  return "?";
}

bool IsValidUtf8(std::string_view text) {
  std::size_t i = 0;
  char32_t code_point = 0;
  while (i < text.size())
    if (!NextUtf8(text, i, code_point)) return false;
  return true;
}

std::string DecodeText(std::string_view bytes, const std::string& source_name, TextEncoding* encoding) {
  TextEncoding detected = TextEncoding::kUtf8;
  std::string out;
  const auto at = [&](std::size_t k) { return static_cast<std::uint8_t>(bytes[k]); };
  if (bytes.size() >= 3 && at(0) == 0xEF && at(1) == 0xBB && at(2) == 0xBF) {
    bytes.remove_prefix(3);
    detected = IsValidUtf8(bytes) ? TextEncoding::kUtf8WithBom : TextEncoding::kLatin1;
  } else if (bytes.size() >= 2 && at(0) == 0xFE && at(1) == 0xFF) {
    detected = TextEncoding::kUtf16Be;
    out = DecodeUtf16(bytes, 2, true, source_name);
  } else if (bytes.size() >= 2 && at(0) == 0xFF && at(1) == 0xFE) {
    detected = TextEncoding::kUtf16Le;
    out = DecodeUtf16(bytes, 2, false, source_name);
  } else if (bytes.size() >= 2 && at(0) == 0 && at(1) != 0) {
    // Text starting with NUL is not UTF-8 text; an ASCII character in UTF-16 BE looks like this.
    detected = TextEncoding::kUtf16Be;
    out = DecodeUtf16(bytes, 0, true, source_name);
  } else if (bytes.size() >= 2 && at(0) != 0 && at(1) == 0) {
    detected = TextEncoding::kUtf16Le;
    out = DecodeUtf16(bytes, 0, false, source_name);
  } else if (!IsValidUtf8(bytes)) {
    detected = TextEncoding::kLatin1;
  }
  if (detected == TextEncoding::kUtf8 || detected == TextEncoding::kUtf8WithBom) {
    out.assign(bytes);
  } else if (detected == TextEncoding::kLatin1) {
    out = Latin1ToUtf8(bytes);
  }
  if (encoding) *encoding = detected;
  return out;
}

std::string Latin1ToUtf8(std::string_view bytes) {
  std::string out;
  out.reserve(bytes.size() + bytes.size() / 8);
  for (char c : bytes) AppendUtf8(out, static_cast<std::uint8_t>(c));
  return out;
}

std::string EncodeUtf16Be(std::string_view utf8, bool with_bom) { return EncodeUtf16(utf8, with_bom, true); }
std::string EncodeUtf16Le(std::string_view utf8, bool with_bom) { return EncodeUtf16(utf8, with_bom, false); }

std::string NormalizeNewlines(std::string text) {
  if (text.find('\r') == std::string::npos) return text;
  std::size_t write = 0;
  for (std::size_t read = 0; read < text.size(); ++read) {
    if (text[read] == '\r') {
      text[write++] = '\n';
      if (read + 1 < text.size() && text[read + 1] == '\n') ++read;
    } else {
      text[write++] = text[read];
    }
  }
  text.resize(write);
  return text;
}

}  // namespace facecap::io

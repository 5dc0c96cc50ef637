#include "core/io/textgrid_tokenizer.h"

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::io {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }

}  // namespace

const char* ToString(PraatToken::Kind kind) {
  switch (kind) {
    case PraatToken::Kind::kNumber: return "a number";
    case PraatToken::Kind::kString: return "a string";
    case PraatToken::Kind::kFlag: return "a <flag>";
  }
  return "?";
}

bool PraatTokenizer::Next(PraatToken& token) {
  const std::string_view text = text_;
  const std::size_t n = text.size();
  std::size_t& i = position_;
  std::uint64_t& line = line_;
  while (i < n) {
    const char c = text[i];
    if (c == '\n') {
      ++line, ++i;
      continue;
    }
    if (IsSpace(c)) {
      ++i;
      continue;
    }
    if (c == '!') {
      while (i < n && text[i] != '\n') ++i;
      continue;
    }
    token.line = line;
    token.offset = i;
    token.text.clear();
    token.number = 0.0;
    if (c == '"') {
      token.kind = PraatToken::Kind::kString;
      std::size_t k = i + 1;
      while (true) {
        const std::size_t quote = text.find('"', k);
        if (quote == std::string_view::npos)
          throw FormatError::AtLine(source_name_, token.line,
                                    "a closing '\"' for the string that starts on this line (file truncated?)");
        token.text.append(text.substr(k, quote - k));
        if (quote + 1 < n && text[quote + 1] == '"') {  // "" is an escaped quote
          token.text.push_back('"');
          k = quote + 2;
          continue;
        }
        i = quote + 1;
        break;
      }
      for (char t : token.text) line += t == '\n';
      return true;
    }
    if (c == '<') {
      std::size_t k = i + 1;
      while (k < n && text[k] != '>' && !IsSpace(text[k])) ++k;
      if (k >= n || text[k] != '>')
        throw FormatError::AtLine(source_name_, line, "a closing '>' for the flag \"" + std::string(text.substr(i, k - i)) + "\"");
      token.kind = PraatToken::Kind::kFlag;
      token.text.assign(text.substr(i + 1, k - i - 1));
      i = k + 1;
      return true;
    }
    std::size_t end = i;
    const bool number = IsDigit(c) || c == '+' || c == '-' || (c == '.' && i + 1 < n && IsDigit(text[i + 1]));
    if (number) {
      while (end < n && !IsSpace(text[end])) ++end;
      const std::string_view word = text.substr(i, end - i);
      token.kind = PraatToken::Kind::kNumber;
      if (word == "--undefined--") {
        token.number = std::numeric_limits<double>::quiet_NaN();
      } else if (!ParseDouble(word, token.number)) {
        throw FormatError::AtLine(source_name_, line, "a number, found \"" + std::string(word.substr(0, 40)) + "\"");
      }
      i = end;
      return true;
    }
    // Any other word is a label (`xmin`, `=`, `item [1]:`); a quote ends it so that
    // `text="a"` written without spaces still yields its string.
    while (end < n && !IsSpace(text[end]) && text[end] != '"') ++end;
    i = end;
  }
  return false;
}

std::vector<PraatToken> TokenizePraatText(std::string_view text, const std::string& source_name) {
  PraatTokenizer tokenizer(text, source_name);
  std::vector<PraatToken> tokens;
  PraatToken token;
  while (tokenizer.Next(token)) tokens.push_back(token);
  return tokens;
}

}  // namespace facecap::io

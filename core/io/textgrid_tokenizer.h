#pragma once
// Praat's text-file tokeniser. Praat reads its text files in free layout: it looks for the next
// number, quoted string or <flag> and skips every other word, which is how the long format's
// `xmin =`, `intervals [3]:` and ELAN's `item[1]:` labels are ignored. `!` at the start of a
// word comments out the rest of the line.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace facecap::io {

struct PraatToken {
  enum class Kind { kNumber, kString, kFlag };
  Kind kind = Kind::kNumber;
  double number = 0.0;  // kNumber; NaN for Praat's "--undefined--"
  std::string text;     // kString: the unescaped content (UTF-8); kFlag: the word inside < >
  std::uint64_t line = 1;   // 1-based line where the token starts
  std::size_t offset = 0;   // byte offset in the tokenised text
};

// `text` is UTF-8 with LF line ends (see NormalizeNewlines). Words starting with a digit, '+',
// '-' or '.' followed by a digit are numbers and must parse whole. Throws FormatError naming
// `source_name` and the line for an unterminated string or flag and for a malformed number.
std::vector<PraatToken> TokenizePraatText(std::string_view text, const std::string& source_name);

const char* ToString(PraatToken::Kind kind);

}  // namespace facecap::io

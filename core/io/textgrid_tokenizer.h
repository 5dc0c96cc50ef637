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

// Reads the tokens of `text` one at a time (a TextGrid of an hour of phones is ~300 000 tokens;
// they are never all held). `text` is UTF-8 with LF line ends (see NormalizeNewlines) and must
// outlive the tokenizer. Words starting with a digit, '+', '-' or '.' followed by a digit are
// numbers and must parse whole. Next throws FormatError naming `source_name` and the line for an
// unterminated string or flag and for a malformed number.
class PraatTokenizer {
 public:
  PraatTokenizer(std::string_view text, const std::string& source_name) : text_(text), source_name_(source_name) {}
  // The next token into `token`; false at the end of the text.
  bool Next(PraatToken& token);
  // Bytes not yet read: every token but the last takes at least two, which bounds what is left.
  std::size_t RemainingBytes() const { return text_.size() - position_; }

 private:
  std::string_view text_;
  const std::string& source_name_;
  std::size_t position_ = 0;
  std::uint64_t line_ = 1;
};

// Every token at once (tests and tools).
std::vector<PraatToken> TokenizePraatText(std::string_view text, const std::string& source_name);

const char* ToString(PraatToken::Kind kind);

}  // namespace facecap::io

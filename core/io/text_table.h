#pragma once
// Fast scanning and writing of tab-separated numeric tables (QTM TSV, TRC).
//
// Marker exports are hundreds of megabytes of short numeric fields, so the readers walk the buffer
// with a raw pointer and std::from_chars instead of splitting lines into strings: a field is parsed
// where it lies and the pointer is left on the separator that ended it. Line terminators are LF,
// CRLF or a lone CR, as everywhere else in facecap (see LineReader).
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "core/io/file_util.h"

namespace facecap::io::text {

inline bool IsLineEnd(char c) { return c == '\n' || c == '\r'; }
inline bool AtLineEnd(const char* p, const char* end) { return p == end || IsLineEnd(*p); }

// Start of the next line after the one `p` is in (past its LF, CRLF or CR), or `end`.
const char* NextLine(const char* p, const char* end);
// The terminator (or `end`) of the line starting at `p`.
const char* LineEnd(const char* p, const char* end);
// Number of lines in [p, end) that are not empty: an upper bound on the data rows left, used to
// size matrices without trusting a header count.
std::int64_t CountNonEmptyLines(const char* p, const char* end);

// True when a line whose first (trimmed) field is `first` is a data row: it starts with a number,
// NaN/Inf or is empty. Header keys and column headers start with a letter.
bool StartsDataRow(std::string_view first);

// Rates and times beyond these are not captures but corrupt headers; rejecting them keeps every
// time a writer computes ((first_frame + i) / rate) finite, so what we read we can write back.
constexpr double kMinRateHz = 1e-6;
constexpr double kMaxRateHz = 1e9;
constexpr double kMaxSeconds = 1e12;
inline bool IsSaneRate(double rate_hz) { return rate_hz >= kMinRateHz && rate_hz <= kMaxRateHz; }
inline bool IsSaneTime(double seconds) { return std::abs(seconds) <= kMaxSeconds; }

// The rate of `rows` samples spanning [first_time, last_time] seconds (rows >= 2, last > first).
// Times printed with few decimals give 199.9998…: within 5e-4 of an integer rate it is snapped.
double RateFromTimes(std::int64_t rows, double first_time, double last_time);

enum class Field { kValue, kEmpty, kBad };

inline bool AtFieldEnd(const char* p, const char* end) { return p == end || *p == '\t' || IsLineEnd(*p); }

// Parses the numeric field at `p` and leaves `p` on the tab, line terminator or `end` that ended
// it. Spaces around the number and a leading '+' are tolerated (slow path). kEmpty when the field
// holds nothing; kBad when it is not one number (e.g. a decimal comma), with `p` left where parsing
// stopped. NaN and infinity parse as values: callers apply their format's rule.
template <typename T>
Field ScanNumberSlow(const char*& p, const char* end, T& value) {
  const char* q = p;
  while (q != end && *q == ' ') ++q;
  if (AtFieldEnd(q, end)) {
    p = q;
    return Field::kEmpty;
  }
  if (*q == '+') ++q;
  const auto result = std::from_chars(q, end, value);
  if (result.ec != std::errc()) {
    p = q;
    return Field::kBad;
  }
  q = result.ptr;
  while (q != end && *q == ' ') ++q;
  p = q;
  return AtFieldEnd(q, end) ? Field::kValue : Field::kBad;
}

template <typename T>
inline Field ScanNumber(const char*& p, const char* end, T& value) {
  const auto result = std::from_chars(p, end, value);
  if (result.ec == std::errc() && AtFieldEnd(result.ptr, end)) [[likely]] {
    p = result.ptr;
    return Field::kValue;
  }
  return ScanNumberSlow(p, end, value);
}

// Moves `p` to the tab or line terminator that ends the current field.
inline void SkipField(const char*& p, const char* end) {
  while (p != end && *p != '\t' && !IsLineEnd(*p)) ++p;
}

// The text of the field at `p`, trimmed of spaces; `p` is left on its separator.
std::string_view TakeField(const char*& p, const char* end);

// Splits one line (no terminator) on tabs, trimming spaces from each field.
void SplitTabs(std::string_view line, std::vector<std::string_view>& fields);

// Appends text to a growing buffer without per-value allocations. Reserve() before writing a
// bounded run (a row) so the hot path is a pointer bump; the buffer grows geometrically.
class Builder {
 public:
  explicit Builder(std::size_t expected_bytes = 0);
  // Makes room for at least `bytes` more characters.
  void Reserve(std::size_t bytes) {
    if (static_cast<std::size_t>(limit_ - cursor_) < bytes) [[unlikely]] Grow(bytes);
  }
  // Every Put checks its room: a missed Reserve() elsewhere must cost a branch, not memory safety
  // (the fuzzer found exactly that), and the check is a predictable compare.
  void Put(char c) {
    Reserve(1);
    *cursor_++ = c;
  }
  void Put(std::string_view text) {
    Reserve(text.size());
    std::memcpy(cursor_, text.data(), text.size());
    cursor_ += text.size();
  }
  // Shortest text that reads back to exactly `value`; whole numbers without an exponent
  // (FormatShortestTo), so a count or rate of 100000 is never written "1e+05".
  void PutFloat(float value) {
    Reserve(kNumberBytes);
    cursor_ = FormatShortestTo(cursor_, limit_, value);
  }
  void PutDouble(double value) {
    Reserve(kNumberBytes);
    cursor_ = FormatShortestTo(cursor_, limit_, value);
  }
  void PutInt(std::int64_t value) {
    Reserve(kNumberBytes);
    cursor_ = std::to_chars(cursor_, limit_, value).ptr;
  }
  // Appends a text field with tabs and line breaks replaced by spaces, so it stays one field.
  void PutFieldText(std::string_view text);
  // Appends "\tx\ty\tz" for each marker of `row` (3 floats per marker), or `missing` for a marker
  // with a NaN coordinate; throws Error naming `format`, the marker and `frame_number` for ±Inf.
  void PutMarkerRow(const float* row, const std::vector<std::string>& names, std::string_view missing,
                    std::string_view format, std::int64_t frame_number);
  std::string Finish();

  static constexpr std::size_t kNumberBytes = 32;

 private:
  void Grow(std::size_t bytes);
  std::string buffer_;
  char* cursor_ = nullptr;
  char* limit_ = nullptr;
};

}  // namespace facecap::io::text

#pragma once
// File helpers shared by every format: whole-file reads with clear errors, atomic writes (a file
// is either the old one or the complete new one, never half-written), and text scanning.
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace facecap::io {

// Whole file as bytes. Throws IoError naming the file when it cannot be opened or read.
std::string ReadFileBytes(const std::filesystem::path& path);
// The first up to `max_bytes` bytes (for format sniffing). Throws IoError.
std::string ReadFileHead(const std::filesystem::path& path, std::size_t max_bytes);

// Writes `bytes` to `path` through a temporary file in the same folder and a rename, after fsync.
// Throws IoError (with the OS reason, e.g. "No space left on device") and leaves `path` untouched.
// `durable = false` skips the fsync (readers still see the old or the whole new file): for derived
// files written in bulk, whose caller syncs the file system once at the end (SyncFileSystem).
void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes, bool durable = true);
// Flushes the file system holding `path` (syncfs); throws IoError naming the path.
void SyncFileSystem(const std::filesystem::path& path);

// Iterates the lines of a text, accepting LF, CRLF and CR endings. Line numbers are 1-based.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // Next line without its terminator; false at the end.
  bool Next(std::string_view& line);
  std::uint64_t line_number() const { return line_number_; }
  // Byte offset of the start of the line last returned.
  std::size_t line_offset() const { return line_offset_; }
  bool at_end() const { return position_ >= text_.size(); }

 private:
  std::string_view text_;
  std::size_t position_ = 0;
  std::size_t line_offset_ = 0;
  std::uint64_t line_number_ = 0;
};

std::string_view Trim(std::string_view text);
// Splits on every `separator` (empty fields kept).
void SplitInto(std::string_view text, char separator, std::vector<std::string_view>& fields);
// Splits on runs of spaces and tabs (no empty fields).
void SplitWhitespaceInto(std::string_view text, std::vector<std::string_view>& fields);
bool StartsWith(std::string_view text, std::string_view prefix);
// Case-insensitive ASCII comparison.
bool EqualsIgnoreCase(std::string_view a, std::string_view b);
// Strips a UTF-8 byte-order mark if present.
std::string_view StripUtf8Bom(std::string_view text);

// Locale-independent number parsing of the whole (trimmed) field; false when it is not a number.
bool ParseDouble(std::string_view text, double& value);
bool ParseFloat(std::string_view text, float& value);
bool ParseInt64(std::string_view text, std::int64_t& value);

// Shortest text that reads back to exactly `value` (round-trip exact).
std::string FormatDouble(double value);
std::string FormatFloat(float value);

}  // namespace facecap::io

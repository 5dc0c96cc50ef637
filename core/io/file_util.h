#pragma once
// File helpers shared by every format: whole-file reads with clear errors, atomic writes (a file
// is either the old one or the complete new one, never half-written), and text scanning.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace facecap::io {

// Every reader opens its input through these, so none can be handed a FIFO, a device or a folder:
// opening a FIFO for reading blocks until a writer comes, and a device can stream without end.
// Throws IoError naming the path and what it is ("a FIFO (named pipe), not a regular file"), checked
// before the file is opened for reading.
void RequireRegularFile(const std::filesystem::path& path);
// RequireRegularFile, then opens without blocking and checks the open descriptor again (a path
// swapped for a FIFO in between cannot block either). Returns a close-on-exec descriptor in
// blocking mode, which the caller closes. Throws IoError.
int OpenRegularFileForReading(const std::filesystem::path& path);

// Whole file as bytes. Throws IoError naming the file when it cannot be opened or read.
std::string ReadFileBytes(const std::filesystem::path& path);
// The first up to `max_bytes` bytes (for format sniffing). Throws IoError.
std::string ReadFileHead(const std::filesystem::path& path, std::size_t max_bytes);

// Writes `bytes` to `path` through a temporary file in the same folder and a rename, after fsync.
// Throws IoError (with the OS reason, e.g. "No space left on device") and leaves `path` untouched.
// `durable = false` skips the fsync (readers still see the old or the whole new file): for derived
// files written in bulk, whose caller syncs the file system once at the end (SyncFileSystem).
// First removes what killed writers left for `path` (RemoveStaleTemporaries).
void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes, bool durable = true);

// The same, in pieces: for outputs too large to hold whole (an hour of synthesised FAPs or markers
// is 50–100 MB), encoded chunk by chunk into a reused buffer. The bytes go to TemporaryPathFor(path);
// Commit() puts them in place (fsync'd first when durable). Destroyed without Commit — an
// exception while encoding — the temporary is removed and `path` is untouched. Throws IoError.
// Every kWritebackBytes written, the disk write of what came so far is started (sync_file_range),
// so the disk works while the next chunk is encoded, not only from Commit's fsync on. A disk
// slower than the encoding still sets the pace (an hour's C3D and .fap, 141 MB, wait 0.06–0.16 s
// in fsync on a 320–520 MB/s disk either way); the start took up to 15 % off their write time.
class AtomicFileWriter {
 public:
  static constexpr std::uint64_t kWritebackBytes = std::uint64_t{4} << 20;
  explicit AtomicFileWriter(std::filesystem::path path);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  void Write(std::string_view bytes);
  void Commit(bool durable = true);
  // Bytes written so far, and how many of them (from the start) had their disk write started:
  // all but the last less than kWritebackBytes.
  std::uint64_t written_bytes() const { return written_; }
  std::uint64_t writeback_started_bytes() const { return writeback_started_; }

 private:
  [[noreturn]] void Fail(const char* what);
  std::filesystem::path path_, folder_, temporary_;
  int fd_ = -1;
  std::uint64_t written_ = 0, writeback_started_ = 0;
  bool have_folder_time_ = false;
  std::int64_t folder_seconds_ = 0, folder_nanoseconds_ = 0;
};

// The temporary an atomic write of `path` goes through: "<path>.tmp-<pid>-<n>" beside it. Every
// atomic writer in facecap names its temporaries so, which is what lets RemoveStaleTemporaries know
// them for ours.
std::filesystem::path TemporaryPathFor(const std::filesystem::path& path);
// Removes the temporaries of `path` ("<name>.tmp-<pid>-<n>" exactly) whose process no longer runs,
// as a killed `facecap convert` leaves them; those of live processes (including this one) are left
// alone, as is every other file. Best effort: returns how many were removed, never throws. A
// folder is listed once and again only when it changes, so writing many files into one folder
// stays linear.
int RemoveStaleTemporaries(const std::filesystem::path& path);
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

// Shortest text that reads back to exactly `value` (round-trip exact). A whole number below 1e15
// in magnitude is written without an exponent ("100000", never "1e+05"): counts, frame numbers and
// rates are read back by integer parsers, ours and other programs'.
std::string FormatDouble(double value);
std::string FormatFloat(float value);
// The same into [first, last) (at least 32 characters); returns the end of the text.
template <typename T>
char* FormatShortestTo(char* first, char* last, T value) {
  const bool whole = value > T(-1e15) && value < T(1e15) && value == std::trunc(value);  // false for NaN
  if (whole) return std::to_chars(first, last, value, std::chars_format::fixed).ptr;
  return std::to_chars(first, last, value).ptr;
}

}  // namespace facecap::io

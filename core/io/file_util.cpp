#include "core/io/file_util.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>

#include "core/error.h"

namespace facecap::io {

namespace {

// ifstream opens a folder without complaint on Linux and then reports an absurd size; refuse
// folders up front so the message is about the path rather than an allocation failure.
void RefuseFolder(const std::filesystem::path& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error))
    throw IoError("cannot read " + path.string() + ": it is a folder, not a file");
}

}  // namespace

std::string ReadFileBytes(const std::filesystem::path& path) {
  RefuseFolder(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + path.string() + ": " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IoError("cannot read " + path.string() + " (not a regular file?)");
  in.seekg(0, std::ios::beg);
  std::string bytes(static_cast<size_t>(size), '\0');
  if (size > 0 && !in.read(bytes.data(), size))
    throw IoError("cannot read " + path.string() + ": " + std::strerror(errno));
  return bytes;
}

std::string ReadFileHead(const std::filesystem::path& path, std::size_t max_bytes) {
  RefuseFolder(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + path.string() + ": " + std::strerror(errno));
  std::string bytes(max_bytes, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(max_bytes));
  bytes.resize(static_cast<size_t>(in.gcount()));
  return bytes;
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes, bool durable) {
  std::random_device entropy;
  const std::filesystem::path temporary =
      path.string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(entropy() & 0xffff);
  auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    ::unlink(temporary.c_str());
    throw IoError(std::string("cannot ") + what + " " + path.string() + ": " + reason);
  };
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("create");
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      fail("write");
    }
    written += static_cast<size_t>(n);
  }
  if (durable && ::fsync(fd) != 0) {
    ::close(fd);
    fail("flush");
  }
  if (::close(fd) != 0) fail("close");
  if (::rename(temporary.c_str(), path.c_str()) != 0) fail("rename into");
}

bool LineReader::Next(std::string_view& line) {
  if (position_ >= text_.size()) return false;
  line_offset_ = position_;
  // memchr keeps this at memory speed on large exports; a lone CR (old Mac files) also ends a line.
  const char* begin = text_.data() + position_;
  const std::size_t rest = text_.size() - position_;
  const void* lf = std::memchr(begin, '\n', rest);
  std::size_t end = lf ? static_cast<std::size_t>(static_cast<const char*>(lf) - text_.data()) : text_.size();
  if (const void* cr = std::memchr(begin, '\r', end - position_))
    end = static_cast<std::size_t>(static_cast<const char*>(cr) - text_.data());
  line = text_.substr(position_, end - position_);
  if (end < text_.size()) {
    const bool carriage_return = text_[end] == '\r';
    ++end;
    if (carriage_return && end < text_.size() && text_[end] == '\n') ++end;  // CRLF
  }
  position_ = end;
  ++line_number_;
  return true;
}

std::string_view Trim(std::string_view text) {
  std::size_t begin = 0, end = text.size();
  while (begin < end && (text[begin] == ' ' || text[begin] == '\t' || text[begin] == '\r' || text[begin] == '\n'))
    ++begin;
  while (end > begin && (text[end - 1] == ' ' || text[end - 1] == '\t' || text[end - 1] == '\r' ||
                         text[end - 1] == '\n'))
    --end;
  return text.substr(begin, end - begin);
}

void SplitInto(std::string_view text, char separator, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t next = text.find(separator, start);
    if (next == std::string_view::npos) {
      fields.push_back(text.substr(start));
      return;
    }
    fields.push_back(text.substr(start, next - start));
    start = next + 1;
  }
}

void SplitWhitespaceInto(std::string_view text, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < text.size() && text[i] != ' ' && text[i] != '\t') ++i;
    if (i > start) fields.push_back(text.substr(start, i - start));
  }
}

bool StartsWith(std::string_view text, std::string_view prefix) {
  return text.size() >= prefix.size() && text.substr(0, prefix.size()) == prefix;
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

std::string_view StripUtf8Bom(std::string_view text) {
  if (StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);
  return text;
}

namespace {

template <typename T>
bool ParseNumber(std::string_view text, T& value) {
  text = Trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  auto result = std::from_chars(text.data(), end, value);
  return result.ec == std::errc() && result.ptr == end;
}

}  // namespace

bool ParseDouble(std::string_view text, double& value) { return ParseNumber(text, value); }
bool ParseFloat(std::string_view text, float& value) { return ParseNumber(text, value); }
bool ParseInt64(std::string_view text, std::int64_t& value) { return ParseNumber(text, value); }

std::string FormatDouble(double value) {
  std::array<char, 32> buffer{};
  auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

std::string FormatFloat(float value) {
  std::array<char, 32> buffer{};
  auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

void SyncFileSystem(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IoError("cannot open " + path.string() + " to flush it: " + std::strerror(errno));
  const int result = ::syncfs(fd);
  const int error = errno;
  ::close(fd);
  if (result != 0) throw IoError("cannot flush the file system of " + path.string() + ": " + std::strerror(error));
}

}  // namespace facecap::io

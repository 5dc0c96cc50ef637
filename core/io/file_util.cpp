#include "core/io/file_util.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "core/error.h"

namespace facecap::io {

namespace {

// What kind of non-regular file `mode` is, for the message.
const char* KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

[[noreturn]] void RefuseKind(const std::filesystem::path& path, mode_t mode) {
  throw IoError("cannot read " + path.string() + ": it is " + KindOf(mode) +
                ", not a regular file; facecap reads only regular files");
}

class Descriptor {
 public:
  explicit Descriptor(int fd) : fd_(fd) {}
  ~Descriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

// read() until `size` bytes or the end of the file; returns the bytes read. Throws IoError.
std::size_t ReadFully(int fd, char* data, std::size_t size, const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::read(fd, data + done, size - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError("cannot read " + path.string() + ": " + std::strerror(errno));
    }
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  return done;
}

}  // namespace

void RequireRegularFile(const std::filesystem::path& path) {
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0) throw IoError("cannot open " + path.string() + ": " + std::strerror(errno));
  if (!S_ISREG(status.st_mode)) RefuseKind(path, status.st_mode);
}

int OpenRegularFileForReading(const std::filesystem::path& path) {
  RequireRegularFile(path);
  Descriptor fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
  if (fd.get() < 0) throw IoError("cannot open " + path.string() + ": " + std::strerror(errno));
  struct stat status {};
  if (::fstat(fd.get(), &status) != 0) throw IoError("cannot read " + path.string() + ": " + std::strerror(errno));
  if (!S_ISREG(status.st_mode)) RefuseKind(path, status.st_mode);
  const int flags = ::fcntl(fd.get(), F_GETFL);
  if (flags < 0 || ::fcntl(fd.get(), F_SETFL, flags & ~O_NONBLOCK) != 0)
    throw IoError("cannot read " + path.string() + ": " + std::strerror(errno));
  return fd.release();
}

std::string ReadFileBytes(const std::filesystem::path& path) {
  const Descriptor fd(OpenRegularFileForReading(path));
  struct stat status {};
  if (::fstat(fd.get(), &status) != 0) throw IoError("cannot read " + path.string() + ": " + std::strerror(errno));
  std::string bytes(static_cast<std::size_t>(status.st_size), '\0');
  bytes.resize(ReadFully(fd.get(), bytes.data(), bytes.size(), path));  // a file that shrank meanwhile
  return bytes;
}

std::string ReadFileHead(const std::filesystem::path& path, std::size_t max_bytes) {
  const Descriptor fd(OpenRegularFileForReading(path));
  std::string bytes(max_bytes, '\0');
  bytes.resize(ReadFully(fd.get(), bytes.data(), bytes.size(), path));
  return bytes;
}

namespace {

// "<name>.tmp-<pid>-<n>" → pid, when `file` is exactly that for `name`.
std::optional<pid_t> TemporaryOwner(std::string_view file, std::string_view name) {
  const std::string_view marker = ".tmp-";
  if (file.size() <= name.size() + marker.size() || file.substr(0, name.size()) != name ||
      file.substr(name.size(), marker.size()) != marker)
    return std::nullopt;
  const std::string_view rest = file.substr(name.size() + marker.size());
  const std::size_t dash = rest.find('-');
  if (dash == std::string_view::npos || dash == 0 || dash + 1 == rest.size()) return std::nullopt;
  for (std::size_t i = 0; i < rest.size(); ++i)
    if (i != dash && (rest[i] < '0' || rest[i] > '9')) return std::nullopt;
  long long pid = 0;
  const auto parsed = std::from_chars(rest.data(), rest.data() + dash, pid);
  if (parsed.ec != std::errc() || pid <= 0 || pid > std::numeric_limits<pid_t>::max()) return std::nullopt;
  return static_cast<pid_t>(pid);
}

bool ProcessRuns(pid_t pid) {
  if (pid == ::getpid()) return true;
  return ::kill(pid, 0) == 0 || errno != ESRCH;  // EPERM: it runs, as another user
}

// Per folder: its temporaries by target name, as last listed, and the folder's change time then.
// Listing a folder per write would make writing N files into it quadratic.
struct FolderTemporaries {
  struct timespec changed {};
  std::map<std::string, std::vector<std::string>, std::less<>> by_target;  // target name → temporaries
};

std::mutex temporaries_mutex;
std::map<std::string, FolderTemporaries> temporaries_by_folder;

bool SameTime(const struct timespec& a, const struct timespec& b) {
  return a.tv_sec == b.tv_sec && a.tv_nsec == b.tv_nsec;
}

std::optional<struct timespec> ChangeTime(const std::filesystem::path& folder) {
  struct stat status {};
  if (::stat(folder.c_str(), &status) != 0) return std::nullopt;
  return status.st_mtim;
}

// Lists `folder`'s entries that look like "<anything>.tmp-<pid>-<n>", grouped by <anything>.
FolderTemporaries ListTemporaries(const std::filesystem::path& folder, const struct timespec& changed) {
  FolderTemporaries listed;
  listed.changed = changed;
  DIR* dir = ::opendir(folder.c_str());
  if (dir == nullptr) return listed;
  while (const dirent* entry = ::readdir(dir)) {
    const std::string_view file = entry->d_name;
    const std::size_t marker = file.rfind(".tmp-");
    if (marker == std::string_view::npos || marker == 0) continue;
    const std::string_view target = file.substr(0, marker);
    if (TemporaryOwner(file, target)) listed.by_target[std::string(target)].emplace_back(file);
  }
  ::closedir(dir);
  return listed;
}

// After our own write changed the folder, remembers its new change time so that change alone
// does not cause a new listing.
void NoteOwnChange(const std::filesystem::path& folder, const struct timespec& before) {
  const auto after = ChangeTime(folder);
  if (!after) return;
  const std::lock_guard<std::mutex> lock(temporaries_mutex);
  auto found = temporaries_by_folder.find(folder.string());
  if (found != temporaries_by_folder.end() && SameTime(found->second.changed, before)) found->second.changed = *after;
}

}  // namespace

std::filesystem::path TemporaryPathFor(const std::filesystem::path& path) {
  static std::atomic<std::uint32_t> counter{std::random_device{}() & 0xffff};
  return path.string() + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++ & 0xffffff);
}

int RemoveStaleTemporaries(const std::filesystem::path& path) {
  const std::filesystem::path folder = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  const std::string name = path.filename().string();
  const auto changed = ChangeTime(folder);
  if (!changed || name.empty()) return 0;
  const std::lock_guard<std::mutex> lock(temporaries_mutex);
  FolderTemporaries& known = temporaries_by_folder[folder.string()];
  if (!SameTime(known.changed, *changed)) known = ListTemporaries(folder, *changed);
  const auto found = known.by_target.find(name);
  if (found == known.by_target.end()) return 0;
  int removed = 0;
  std::vector<std::string>& temporaries = found->second;
  for (auto it = temporaries.begin(); it != temporaries.end();) {
    const auto owner = TemporaryOwner(*it, name);
    if (owner && !ProcessRuns(*owner)) {
      std::error_code error;
      if (std::filesystem::remove(folder / *it, error)) ++removed;
      it = temporaries.erase(it);
    } else {
      ++it;
    }
  }
  if (temporaries.empty()) known.by_target.erase(found);
  return removed;
}

AtomicFileWriter::AtomicFileWriter(std::filesystem::path path) : path_(std::move(path)) {
  RemoveStaleTemporaries(path_);
  folder_ = path_.parent_path().empty() ? std::filesystem::path(".") : path_.parent_path();
  if (const auto before = ChangeTime(folder_)) {
    have_folder_time_ = true;
    folder_seconds_ = before->tv_sec;
    folder_nanoseconds_ = before->tv_nsec;
  }
  temporary_ = TemporaryPathFor(path_);
  fd_ = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("create");
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ < 0) return;
  ::close(fd_);
  ::unlink(temporary_.c_str());
}

void AtomicFileWriter::Fail(const char* what) {
  const std::string reason = std::strerror(errno);
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(temporary_.c_str());
  throw IoError(std::string("cannot ") + what + " " + path_.string() + ": " + reason);
}

void AtomicFileWriter::Write(std::string_view bytes) {
  if (fd_ < 0) throw IoError("cannot write " + path_.string() + ": already committed or failed");
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      Fail("write");
    }
    written += static_cast<size_t>(n);
  }
  written_ += bytes.size();
  if (written_ - writeback_started_ >= kWritebackBytes) {
    // Best effort: a failure here shows again, and is reported, in Commit's fsync.
    ::sync_file_range(fd_, static_cast<off64_t>(writeback_started_), static_cast<off64_t>(written_ - writeback_started_),
                      SYNC_FILE_RANGE_WRITE);
    writeback_started_ = written_;
  }
}

void AtomicFileWriter::Commit(bool durable) {
  if (fd_ < 0) throw IoError("cannot write " + path_.string() + ": already committed or failed");
  if (durable && ::fsync(fd_) != 0) Fail("flush");
  if (::close(std::exchange(fd_, -1)) != 0) Fail("close");
  if (::rename(temporary_.c_str(), path_.c_str()) != 0) Fail("rename into");
  if (have_folder_time_) {
    struct timespec before {};
    before.tv_sec = static_cast<time_t>(folder_seconds_);
    before.tv_nsec = static_cast<long>(folder_nanoseconds_);
    NoteOwnChange(folder_, before);
  }
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes, bool durable) {
  AtomicFileWriter writer(path);
  writer.Write(bytes);
  writer.Commit(durable);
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
  return std::string(buffer.data(), FormatShortestTo(buffer.data(), buffer.data() + buffer.size(), value));
}

std::string FormatFloat(float value) {
  std::array<char, 32> buffer{};
  return std::string(buffer.data(), FormatShortestTo(buffer.data(), buffer.data() + buffer.size(), value));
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

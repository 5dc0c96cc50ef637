#include "acquisition/recorder/journal.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/options.h"
#include "core/utc_time.h"
#include "acquisition/recorder/journal_records.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using namespace journal_records;

// Records the writer makes stay within what any reader accepts by default.
const std::uint32_t kMaxPayload = JournalReadOptions{}.max_record_bytes;

Json DescriptionToJson(const StreamDescription& d) {
  Json analog = Json::array();
  for (const auto& a : d.analog)
    analog.push_back({{"name", a.name}, {"unit", a.unit}, {"rate_hz", a.rate_hz}, {"device_id", a.device_id}});
  return {{"rate_hz", d.rate_hz}, {"unlabelled", d.unlabelled}, {"marker_names", d.marker_names}, {"analog", analog}};
}

// Blocks SIGXFSZ on this thread for one write, so exceeding RLIMIT_FSIZE makes write() fail with
// EFBIG instead of killing the process, then discards the pending signal before unblocking it.
class SigxfszBlock {
 public:
  SigxfszBlock() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGXFSZ);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
  }
  ~SigxfszBlock() {
    sigset_t pending;
    sigemptyset(&pending);
    if (sigpending(&pending) == 0 && sigismember(&pending, SIGXFSZ) == 1) {
      const timespec zero{};
      sigtimedwait(&set_, nullptr, &zero);
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SigxfszBlock(const SigxfszBlock&) = delete;
  SigxfszBlock& operator=(const SigxfszBlock&) = delete;

 private:
  sigset_t set_, old_;
};

// Returns 0 or the errno of the failing write.
int WriteAll(int fd, std::string_view bytes) {
  SigxfszBlock block;
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

// A new directory entry is durable only once its directory is synced.
void SyncDirectory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void JournalOptions::Check() const {
  CheckOption(flush_interval_ms > 0, "JournalOptions", "flush_interval_ms", flush_interval_ms, "must be > 0");
  CheckOption(flush_interval_ms <= 60000, "JournalOptions", "flush_interval_ms", flush_interval_ms,
              "must be <= 60000 (data older than that is at risk)");
  CheckOption(flush_bytes > 0, "JournalOptions", "flush_bytes", flush_bytes, "must be > 0");
}

// Writer -------------------------------------------------------------------------------------------

JournalWriter::JournalWriter(const fs::path& path, const StreamDescription& description, const Json& metadata,
                             JournalOptions options, const std::optional<JournalAudio>& audio)
    : path_(path), options_(options) {
  options_.Check();
  if (audio) {
    CheckOption(audio->format.channels > 0 && static_cast<std::uint32_t>(audio->format.channels) <= kMaxAudioChannels,
                "JournalAudio", "format.channels", audio->format.channels, "must be 1..256");
    CheckOption(audio->format.rate_hz > 0, "JournalAudio", "format.rate_hz", audio->format.rate_hz, "must be > 0");
    audio_channels_ = audio->format.channels;
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int e = errno;
    if (e == EEXIST)
      throw IoError(fmt::format("journal {} already exists: a take is never overwritten; record under a new take id",
                                path.string()));
    throw IoError(fmt::format("cannot create journal {}: {}", path.string(), std::strerror(e)));
  }
  ::flock(fd_, LOCK_EX | LOCK_NB);  // fresh O_EXCL file: nobody else can hold it yet
  Json header{{"format", "facecap-journal"}, {"version", kVersion}, {"stream", DescriptionToJson(description)},
              {"metadata", metadata}, {"created_utc", core::UtcNow()}};
  if (audio)
    header["audio"] = {{"rate_hz", audio->format.rate_hz}, {"channels", audio->format.channels},
                       {"channel_names", audio->format.channel_names}, {"source", audio->source}};
  const std::string text = header.dump(-1, ' ', false, Json::error_handler_t::replace);
  std::string bytes(kMagic, sizeof kMagic);
  PutU32(bytes, kVersion);
  PutCount(bytes, text.size());
  bytes += text;
  PutU32(bytes, Crc32c(bytes));
  // A copy of the header as the first record: a damaged header then costs nothing (the reader
  // finds the copy by its checksum).
  if (text.size() <= kMaxPayload) AppendRecord(bytes, kTypeHeader, kMaxPayload, [&](std::string& out) { out += text; });
  int e = WriteAll(fd_, bytes);
  if (e == 0 && ::fdatasync(fd_) != 0) e = errno;
  if (e != 0) {
    ::close(fd_);
    fd_ = -1;
    throw IoError(fmt::format("cannot write journal header to {}: {}", path.string(), std::strerror(e)));
  }
  SyncDirectory(path.parent_path());
  flusher_ = std::thread([this] { FlusherLoop(); });
}

JournalWriter::~JournalWriter() {
  StopFlusher();
  if (fd_ >= 0) {
    try {
      if (!closed_) FlushNow();
    } catch (...) {  // a destructor must not throw; the failure is already recorded in failed_
    }
    ::close(fd_);
  }
}

void JournalWriter::Append(const Frame& frame) {
  ThrowIfFailed();
  FACECAP_CHECK(!closed_);
  scratch_.clear();
  AppendRecord(scratch_, kTypeFrame, kMaxPayload, [&](std::string& out) { EncodeFrame(frame, out); });
  ++frames_appended_;
  bool wake = false;
  {
    std::lock_guard lock(buffer_mutex_);
    pending_ += scratch_;
    pending_frames_ = frames_appended_;
    wake = pending_.size() >= options_.flush_bytes;
  }
  if (wake) wake_.notify_one();
}

void JournalWriter::AppendEvent(const SourceEvent& event) {
  ThrowIfFailed();
  FACECAP_CHECK(!closed_);
  scratch_.clear();
  AppendRecord(scratch_, kTypeEvent, kMaxPayload, [&](std::string& out) { EncodeEvent(event, out); });
  ++events_appended_;
  std::lock_guard lock(buffer_mutex_);
  pending_ += scratch_;
}

void JournalWriter::AppendAudio(const AudioBlock& block) {
  ThrowIfFailed();
  FACECAP_CHECK(!closed_);
  FACECAP_CHECK(audio_channels_ > 0 && block.channels == audio_channels_);  // a writer made with its format
  if (block.frames() == 0) return;
  scratch_.clear();
  AppendRecord(scratch_, kTypeAudio, kMaxPayload, [&](std::string& out) { EncodeAudio(block, out); });
  audio_samples_appended_ += static_cast<std::uint64_t>(block.frames());
  bool wake = false;
  {
    std::lock_guard lock(buffer_mutex_);
    pending_ += scratch_;
    pending_audio_ = audio_samples_appended_;
    wake = pending_.size() >= options_.flush_bytes;
  }
  if (wake) wake_.notify_one();
}

void JournalWriter::Flush() {
  ThrowIfFailed();
  if (!closed_) FlushNow();
}

void JournalWriter::Close() {
  if (closed_) return;
  ThrowIfFailed();
  StopFlusher();
  {
    std::lock_guard lock(buffer_mutex_);
    AppendRecord(pending_, kTypeClosed, kMaxPayload, [&](std::string& out) {
      PutU64(out, frames_appended_);
      PutU64(out, events_appended_);
    });
  }
  FlushNow();
  const int fd = fd_;
  fd_ = -1;
  closed_ = true;
  if (::close(fd) != 0) Fail("close", errno);
}

void JournalWriter::FlusherLoop() {
  std::unique_lock lock(buffer_mutex_);
  const auto interval = std::chrono::milliseconds(options_.flush_interval_ms);
  while (!stop_) {
    // Bounded wait: wakes at least every flush interval, earlier when the buffer is large.
    wake_.wait_for(lock, interval, [&] { return stop_ || pending_.size() >= options_.flush_bytes; });
    if (stop_) break;
    lock.unlock();
    try {
      FlushNow();
    } catch (const Error&) {  // recorded by Fail(); the feeding thread throws it on its next call
      lock.lock();
      break;
    }
    lock.lock();
  }
}

void JournalWriter::FlushNow() {
  std::lock_guard io(io_mutex_);
  std::string data;
  std::uint64_t frames = 0, audio = 0;
  {
    std::lock_guard lock(buffer_mutex_);
    if (failed_.load()) throw IoError(failure_message_);
    data.swap(pending_);
    frames = pending_frames_;
    audio = pending_audio_;
  }
  if (data.empty()) return;
  if (const int e = WriteAll(fd_, data); e != 0) Fail("write", e);
  if (::fdatasync(fd_) != 0) Fail("fdatasync", errno);
  durable_frames_.store(frames, std::memory_order_release);
  durable_audio_.store(audio, std::memory_order_release);
}

void JournalWriter::ThrowIfFailed() const {
  if (!failed_.load(std::memory_order_acquire)) return;
  std::lock_guard lock(buffer_mutex_);
  throw IoError(failure_message_);
}

void JournalWriter::StopFlusher() {
  {
    std::lock_guard lock(buffer_mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  if (flusher_.joinable()) flusher_.join();
}

void JournalWriter::Fail(const std::string& what, int error_number) {
  std::lock_guard lock(buffer_mutex_);
  if (!failed_.load()) {
    failure_message_ = fmt::format(
        "take stopped: cannot {} the journal {}: {}. The journal is intact up to its last complete record ({} "
        "frames on disk); free space or raise the file size limit, then recover the session to finalise it",
        what, path_.string(), std::strerror(error_number), durable_frames_.load());
    failed_.store(true, std::memory_order_release);
  }
  throw IoError(failure_message_);
}

// Reader: journal_reader.cpp --------------------------------------------------------------------

bool JournalIsClosed(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st {};
  char tail[kClosedRecordBytes];
  bool closed = false;
  if (::fstat(fd, &st) == 0 && st.st_size >= static_cast<off_t>(kHeaderFixed + 4 + kClosedRecordBytes) &&
      ::pread(fd, tail, sizeof tail, st.st_size - static_cast<off_t>(sizeof tail)) == static_cast<ssize_t>(sizeof tail)) {
    closed = GetU32(tail) == kTypeClosed && GetU32(tail + 4) == 16 &&
             GetU32(tail + 24) == Crc32c(std::string_view(tail, 24));
  }
  ::close(fd);
  return closed;
}

bool JournalIsInUse(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool in_use = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // also drops our shared lock
  return in_use;
}

}  // namespace facecap::acq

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
#include <ctime>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/options.h"

namespace facecap::acq {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr char kMagic[8] = {'F', 'C', 'J', 'R', 'N', 'L', '\r', '\n'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderFixed = 16;  // magic, version, JSON length
constexpr std::uint32_t kTypeFrame = 0x4D415246;   // "FRAM"
constexpr std::uint32_t kTypeEvent = 0x544E5645;   // "EVNT"
constexpr std::uint32_t kTypeClosed = 0x534F4C43;  // "CLOS"
constexpr std::size_t kRecordOverhead = 12;        // type, length, CRC
constexpr std::size_t kClosedRecordBytes = kRecordOverhead + 16;

constexpr std::array<std::uint32_t, 256> MakeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t crc = i;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ ((crc & 1u) ? 0x82F63B78u : 0u);
    table[i] = crc;
  }
  return table;
}
constexpr auto kCrcTable = MakeCrcTable();

// Little-endian encoding, independent of the host's byte order.
void PutU32(std::string& out, std::uint32_t v) {
  const char b[4] = {static_cast<char>(v), static_cast<char>(v >> 8), static_cast<char>(v >> 16), static_cast<char>(v >> 24)};
  out.append(b, 4);
}
void PutU64(std::string& out, std::uint64_t v) {
  PutU32(out, static_cast<std::uint32_t>(v));
  PutU32(out, static_cast<std::uint32_t>(v >> 32));
}
void PutF32(std::string& out, float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, 4);
  PutU32(out, bits);
}
void PutCount(std::string& out, std::size_t n) {
  // A vector this large cannot be journalled faithfully; it is a programming error upstream.
  FACECAP_CHECK(n <= 0xffffffffu);
  PutU32(out, static_cast<std::uint32_t>(n));
}
void PutFloats(std::string& out, const std::vector<float>& values) {
  PutCount(out, values.size());
  for (float v : values) PutF32(out, v);
}

std::uint32_t GetU32(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8 |
         static_cast<std::uint32_t>(b[2]) << 16 | static_cast<std::uint32_t>(b[3]) << 24;
}

// Bounds-checked cursor over one payload: every read fails (returns false) rather than overrun.
class Cursor {
 public:
  explicit Cursor(std::string_view bytes) : bytes_(bytes) {}
  bool U32(std::uint32_t& v) {
    if (remaining() < 4) return false;
    v = GetU32(bytes_.data() + pos_);
    pos_ += 4;
    return true;
  }
  bool U64(std::uint64_t& v) {
    std::uint32_t lo = 0, hi = 0;
    if (!U32(lo) || !U32(hi)) return false;
    v = static_cast<std::uint64_t>(hi) << 32 | lo;
    return true;
  }
  bool I64(std::int64_t& v) {
    std::uint64_t u = 0;
    if (!U64(u)) return false;
    v = static_cast<std::int64_t>(u);
    return true;
  }
  bool F32(float& v) {
    std::uint32_t bits = 0;
    if (!U32(bits)) return false;
    std::memcpy(&v, &bits, 4);
    return true;
  }
  // A count of items of `item_bytes` each that must fit in what is left (bounded allocation).
  bool Count(std::uint32_t& n, std::size_t item_bytes) { return U32(n) && n <= remaining() / item_bytes; }
  bool Floats(std::vector<float>& values) {
    std::uint32_t n = 0;
    if (!Count(n, 4)) return false;
    values.resize(n);
    for (auto& v : values) F32(v);
    return true;
  }
  bool Bytes(std::string& text, std::size_t n) {
    if (remaining() < n) return false;
    text.assign(bytes_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  std::size_t remaining() const { return bytes_.size() - pos_; }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
};

void EncodeFrame(const Frame& frame, std::string& out) {
  PutU32(out, frame.frame_number);
  PutU64(out, static_cast<std::uint64_t>(frame.timestamp_us));
  PutU64(out, static_cast<std::uint64_t>(frame.received_ns));
  PutFloats(out, frame.positions);
  PutFloats(out, frame.residuals);
  PutCount(out, frame.unlabelled.size());
  for (const auto& p : frame.unlabelled) {
    PutF32(out, p.x);
    PutF32(out, p.y);
    PutF32(out, p.z);
    PutF32(out, p.residual);
    PutU32(out, p.id);
  }
  PutCount(out, frame.analog.size());
  for (const auto& block : frame.analog) {
    PutU32(out, block.device_id);
    PutU32(out, block.first_sample);
    PutU32(out, block.channel_count);
    PutU32(out, block.samples_per_channel);
    PutFloats(out, block.samples);
  }
  PutCount(out, frame.timecodes.size());
  for (const auto& tc : frame.timecodes) {
    PutU32(out, static_cast<std::uint32_t>(tc.kind));
    PutU32(out, tc.hi);
    PutU32(out, tc.lo);
  }
}

bool DecodeFrame(std::string_view payload, Frame& frame) {
  Cursor in(payload);
  std::uint32_t n = 0;
  if (!in.U32(frame.frame_number) || !in.I64(frame.timestamp_us) || !in.I64(frame.received_ns)) return false;
  if (!in.Floats(frame.positions) || !in.Floats(frame.residuals)) return false;
  if (!in.Count(n, 20)) return false;
  frame.unlabelled.resize(n);
  for (auto& p : frame.unlabelled)
    if (!in.F32(p.x) || !in.F32(p.y) || !in.F32(p.z) || !in.F32(p.residual) || !in.U32(p.id)) return false;
  if (!in.Count(n, 20)) return false;
  frame.analog.resize(n);
  for (auto& block : frame.analog)
    if (!in.U32(block.device_id) || !in.U32(block.first_sample) || !in.U32(block.channel_count) ||
        !in.U32(block.samples_per_channel) || !in.Floats(block.samples))
      return false;
  if (!in.Count(n, 12)) return false;
  frame.timecodes.resize(n);
  for (auto& tc : frame.timecodes) {
    std::uint32_t kind = 0;
    if (!in.U32(kind) || !in.U32(tc.hi) || !in.U32(tc.lo)) return false;
    tc.kind = static_cast<Timecode::Kind>(kind);
  }
  return in.remaining() == 0;
}

void EncodeEvent(const SourceEvent& event, std::string& out) {
  PutU32(out, static_cast<std::uint32_t>(event.kind));
  PutU64(out, static_cast<std::uint64_t>(event.received_ns));
  PutCount(out, event.text.size());
  out += event.text;
}

bool DecodeEvent(std::string_view payload, SourceEvent& event) {
  Cursor in(payload);
  std::uint32_t kind = 0, n = 0;
  if (!in.U32(kind) || kind > static_cast<std::uint32_t>(SourceEvent::Kind::kOther)) return false;
  event.kind = static_cast<SourceEvent::Kind>(kind);
  return in.I64(event.received_ns) && in.Count(n, 1) && in.Bytes(event.text, n) && in.remaining() == 0;
}

// Appends type, length, payload (written by `encode` in place) and the CRC.
template <typename Encode>
void AppendRecord(std::string& out, std::uint32_t type, Encode&& encode) {
  const std::size_t start = out.size();
  PutU32(out, type);
  PutU32(out, 0);
  encode(out);
  const std::size_t length = out.size() - start - 8;
  FACECAP_CHECK(length <= JournalReadOptions{}.max_record_bytes);
  const auto l = static_cast<std::uint32_t>(length);
  for (int i = 0; i < 4; ++i) out[start + 4 + static_cast<std::size_t>(i)] = static_cast<char>(l >> (8 * i));
  PutU32(out, Crc32c(std::string_view(out).substr(start)));
}

Json DescriptionToJson(const StreamDescription& d) {
  Json analog = Json::array();
  for (const auto& a : d.analog)
    analog.push_back({{"name", a.name}, {"unit", a.unit}, {"rate_hz", a.rate_hz}, {"device_id", a.device_id}});
  return {{"rate_hz", d.rate_hz}, {"unlabelled", d.unlabelled}, {"marker_names", d.marker_names}, {"analog", analog}};
}

StreamDescription DescriptionFromJson(const Json& j) {
  StreamDescription d;
  d.rate_hz = j.at("rate_hz").get<double>();
  d.unlabelled = j.value("unlabelled", false);
  d.marker_names = j.at("marker_names").get<std::vector<std::string>>();
  for (const auto& a : j.value("analog", Json::array()))
    d.analog.push_back({a.at("name").get<std::string>(), a.value("unit", ""), a.value("rate_hz", 0.0),
                        a.value("device_id", 0u)});
  return d;
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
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

std::uint32_t Crc32c(std::string_view bytes, std::uint32_t crc) {
  crc = ~crc;
  for (unsigned char c : bytes) crc = kCrcTable[(crc ^ c) & 0xffu] ^ (crc >> 8);
  return ~crc;
}

void JournalOptions::Check() const {
  CheckOption(flush_interval_ms > 0, "JournalOptions", "flush_interval_ms", flush_interval_ms, "must be > 0");
  CheckOption(flush_interval_ms <= 60000, "JournalOptions", "flush_interval_ms", flush_interval_ms,
              "must be <= 60000 (data older than that is at risk)");
  CheckOption(flush_bytes > 0, "JournalOptions", "flush_bytes", flush_bytes, "must be > 0");
}

// Writer -------------------------------------------------------------------------------------------

JournalWriter::JournalWriter(const fs::path& path, const StreamDescription& description, const Json& metadata,
                             JournalOptions options)
    : path_(path), options_(options) {
  options_.Check();
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int e = errno;
    if (e == EEXIST)
      throw IoError(fmt::format("journal {} already exists: a take is never overwritten; record under a new take id",
                                path.string()));
    throw IoError(fmt::format("cannot create journal {}: {}", path.string(), std::strerror(e)));
  }
  ::flock(fd_, LOCK_EX | LOCK_NB);  // fresh O_EXCL file: nobody else can hold it yet
  const Json header{{"format", "facecap-journal"}, {"version", kVersion}, {"stream", DescriptionToJson(description)},
                    {"metadata", metadata}, {"created_utc", UtcNow()}};
  const std::string text = header.dump(-1, ' ', false, Json::error_handler_t::replace);
  std::string bytes(kMagic, sizeof kMagic);
  PutU32(bytes, kVersion);
  PutCount(bytes, text.size());
  bytes += text;
  PutU32(bytes, Crc32c(bytes));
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
  AppendRecord(scratch_, kTypeFrame, [&](std::string& out) { EncodeFrame(frame, out); });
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
  AppendRecord(scratch_, kTypeEvent, [&](std::string& out) { EncodeEvent(event, out); });
  ++events_appended_;
  std::lock_guard lock(buffer_mutex_);
  pending_ += scratch_;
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
    AppendRecord(pending_, kTypeClosed, [&](std::string& out) {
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
  std::uint64_t frames = 0;
  {
    std::lock_guard lock(buffer_mutex_);
    if (failed_.load()) throw IoError(failure_message_);
    data.swap(pending_);
    frames = pending_frames_;
  }
  if (data.empty()) return;
  if (const int e = WriteAll(fd_, data); e != 0) Fail("write", e);
  if (::fdatasync(fd_) != 0) Fail("fdatasync", errno);
  durable_frames_.store(frames, std::memory_order_release);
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

// Reader -------------------------------------------------------------------------------------------

JournalContents ParseJournal(std::string_view bytes, const std::string& source_name, const JournalReadOptions& options) {
  JournalContents out;
  out.file_bytes = bytes.size();
  if (bytes.size() < kHeaderFixed + 4 || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw FormatError::AtByte(source_name, 0, "a facecap journal header (magic \"FCJRNL\\r\\n\")");
  const std::uint32_t version = GetU32(bytes.data() + 8);
  if (version != kVersion)
    throw FormatError::AtByte(source_name, 8, fmt::format("journal version {} (this facecap reads {})", version, kVersion));
  const std::uint32_t json_length = GetU32(bytes.data() + 12);
  if (json_length > bytes.size() - kHeaderFixed - 4)
    throw FormatError::AtByte(source_name, 12, fmt::format("a header length that fits the file, not {}", json_length));
  const std::size_t header_end = kHeaderFixed + json_length;
  if (GetU32(bytes.data() + header_end) != Crc32c(bytes.substr(0, header_end)))
    throw FormatError::AtByte(source_name, header_end, "a valid header checksum (the header is damaged)");
  try {
    const Json header = Json::parse(bytes.substr(kHeaderFixed, json_length));
    out.description = DescriptionFromJson(header.at("stream"));
    out.metadata = header.value("metadata", Json::object());
    out.created_utc = header.value("created_utc", "");
  } catch (const nlohmann::json::exception& e) {
    throw FormatError::AtByte(source_name, kHeaderFixed, std::string("a valid JSON header: ") + e.what());
  }

  std::size_t pos = header_end + 4;
  out.valid_bytes = pos;
  while (pos < bytes.size()) {
    const std::size_t left = bytes.size() - pos;
    if (left < kRecordOverhead) {
      out.stop_reason = fmt::format("torn record at byte {}: {} bytes left, a record needs at least {}", pos, left,
                                    kRecordOverhead);
      break;
    }
    const std::uint32_t type = GetU32(bytes.data() + pos);
    const std::uint32_t length = GetU32(bytes.data() + pos + 4);
    if (length > options.max_record_bytes) {
      out.stop_reason = fmt::format("corrupt record at byte {}: length {} exceeds the limit of {} bytes", pos, length,
                                    options.max_record_bytes);
      break;
    }
    if (length > left - kRecordOverhead) {
      out.stop_reason = fmt::format("torn record at byte {}: length {} runs past the end of the file ({} bytes)", pos,
                                    length, bytes.size());
      break;
    }
    const std::string_view covered = bytes.substr(pos, 8 + length);
    if (GetU32(bytes.data() + pos + 8 + length) != Crc32c(covered)) {
      out.stop_reason = fmt::format("checksum mismatch in record at byte {} (torn or corrupt)", pos);
      break;
    }
    const std::string_view payload = covered.substr(8);
    bool ok = true;
    if (type == kTypeFrame) {
      Frame frame;
      ok = DecodeFrame(payload, frame);
      if (ok) out.frames.push_back(std::move(frame));
    } else if (type == kTypeEvent) {
      SourceEvent event;
      ok = DecodeEvent(payload, event);
      if (ok) out.events.push_back(std::move(event));
    } else if (type == kTypeClosed) {
      ok = length == 16;
      if (ok) out.closed = true;
    }  // other types: written by a later version; skipped, their checksum vouches for the framing
    if (!ok) {
      out.stop_reason = fmt::format("corrupt record at byte {}: payload does not parse", pos);
      break;
    }
    pos += kRecordOverhead + length;
    out.valid_bytes = pos;
    if (out.closed && pos < bytes.size()) {
      out.stop_reason = fmt::format("{} bytes after the closed record at byte {} ignored", bytes.size() - pos, pos);
      break;
    }
  }
  return out;
}

JournalContents ReadJournal(const fs::path& path, const JournalReadOptions& options) {
  return ParseJournal(io::ReadFileBytes(path), path.string(), options);
}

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

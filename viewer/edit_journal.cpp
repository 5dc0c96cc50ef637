#include "viewer/edit_journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <chrono>
#include <cstring>
#include <fstream>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/byte_codec.h"
#include "core/io/file_util.h"
#include "core/utc_time.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'F', 'C', 'E', 'D', 'I', 'T', '\r', '\n'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderFixed = 16;
constexpr std::uint32_t kTypePush = 0x48535550;   // "PUSH"
constexpr std::uint32_t kTypeClean = 0x4E454C43;  // "CLEN"
constexpr std::uint32_t kTypeIndex = 0x58444E49;  // "INDX"
constexpr std::size_t kRecordOverhead = 12;

using io::GetU32;
using io::PutF32;
using io::PutF64;
using io::PutI64;
using io::PutString;
using io::PutU32;
using io::PutU64;
using Cursor = io::ByteCursor;

void EncodeBlock(const SampleBlock& block, std::string& out) {
  PutU32(out, static_cast<std::uint32_t>(block.markers.size()));
  for (int m : block.markers) PutU32(out, static_cast<std::uint32_t>(m));
  PutI64(out, block.first);
  PutI64(out, block.frames);
  for (Eigen::Index i = 0; i < block.positions.size(); ++i) PutF32(out, block.positions.data()[i]);
  out.append(reinterpret_cast<const char*>(block.flags.data()), static_cast<std::size_t>(block.flags.size()));
}

bool DecodeBlock(Cursor& in, SampleBlock& block) {
  std::uint32_t n = 0;
  if (!in.U32(n) || n > in.remaining() / 4) return false;
  block.markers.resize(n);
  for (int& m : block.markers)
    if (!in.I32(m) || m < 0) return false;
  if (!in.I64(block.first) || !in.I64(block.frames) || block.first < 0 || block.frames < 0) return false;
  // frames × (12 + 1) bytes per marker must be in the payload before anything is allocated.
  if (n > 0 && static_cast<std::uint64_t>(block.frames) > in.remaining() / (13ull * n)) return false;
  block.positions.resize(block.frames, 3 * static_cast<Eigen::Index>(n));
  block.flags.resize(block.frames, static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < block.positions.size(); ++i)
    if (!in.F32(block.positions.data()[i])) return false;
  for (Eigen::Index i = 0; i < block.flags.size(); ++i)
    if (!in.Byte(block.flags.data()[i])) return false;
  return true;
}

std::uint32_t TypeOf(JournalRecord::Type type) {
  switch (type) {
    case JournalRecord::Type::kPush: return kTypePush;
    case JournalRecord::Type::kClean: return kTypeClean;
    case JournalRecord::Type::kIndex: return kTypeIndex;
  }
  return 0;
}

void EncodePayload(const JournalRecord& record, std::string& out) {
  PutI64(out, record.unix_ms);
  if (record.type == JournalRecord::Type::kClean) return;
  PutI64(out, record.position);
  if (record.type == JournalRecord::Type::kIndex) return;
  const JournalCommand& command = record.command;
  PutU32(out, record.in_base ? 1u : 0u);
  PutU32(out, static_cast<std::uint32_t>(command.kind));
  PutString(out, command.text);
  switch (command.kind) {
    case JournalCommand::Kind::kMarkerEdit:
      EncodeBlock(command.before, out);
      EncodeBlock(command.after, out);
      break;
    case JournalCommand::Kind::kTrim:
      PutI64(out, command.trim.first);
      PutI64(out, command.trim.end);
      break;
    case JournalCommand::Kind::kLabelEdit:
      if (command.label.kind != LabelEdit::Kind::kBoundary && command.label.kind != LabelEdit::Kind::kLabel) {
        // Tier edits carry a whole tier: the edit's own JSON keeps the binary layout of version 1.
        PutU32(out, 2u);
        PutString(out, LabelEditToJson(command.label).dump());
        break;
      }
      PutU32(out, command.label.kind == LabelEdit::Kind::kBoundary ? 0u : 1u);
      PutString(out, command.label.tier);
      PutU32(out, static_cast<std::uint32_t>(command.label.index));
      PutF64(out, command.label.old_s);
      PutF64(out, command.label.new_s);
      PutString(out, command.label.old_label);
      PutString(out, command.label.new_label);
      break;
  }
}

bool SameShape(const SampleBlock& a, const SampleBlock& b) {
  return a.markers == b.markers && a.first == b.first && a.frames == b.frames;
}

bool DecodePayload(std::uint32_t type, std::string_view payload, JournalRecord& record) {
  Cursor in(payload);
  if (!in.I64(record.unix_ms)) return false;
  if (type == kTypeClean) {
    record.type = JournalRecord::Type::kClean;
    return in.remaining() == 0;
  }
  if (!in.I64(record.position)) return false;
  if (type == kTypeIndex) {
    record.type = JournalRecord::Type::kIndex;
    return in.remaining() == 0;
  }
  record.type = JournalRecord::Type::kPush;
  std::uint32_t flags = 0, kind = 0;
  JournalCommand& command = record.command;
  if (!in.U32(flags) || !in.U32(kind) || !in.String(command.text)) return false;
  record.in_base = (flags & 1u) != 0;
  switch (kind) {
    case 1:
      command.kind = JournalCommand::Kind::kMarkerEdit;
      if (!DecodeBlock(in, command.before) || !DecodeBlock(in, command.after) || !SameShape(command.before, command.after))
        return false;
      break;
    case 2:
      command.kind = JournalCommand::Kind::kTrim;
      if (!in.I64(command.trim.first) || !in.I64(command.trim.end) || command.trim.first < 0 || command.trim.end <= command.trim.first)
        return false;
      break;
    case 3: {
      command.kind = JournalCommand::Kind::kLabelEdit;
      std::uint32_t op = 0;
      if (!in.U32(op) || op > 2) return false;
      if (op == 2) {
        std::string text;
        if (!in.String(text)) return false;
        try {
          command.label = LabelEditFromJson(nlohmann::json::parse(text));
        } catch (const std::exception&) {
          return false;  // as a record whose checksum fails: the journal stops here
        }
        break;
      }
      if (!in.String(command.label.tier) || !in.I32(command.label.index) ||
          !in.F64(command.label.old_s) || !in.F64(command.label.new_s) || !in.String(command.label.old_label) ||
          !in.String(command.label.new_label))
        return false;
      command.label.kind = op == 0 ? LabelEdit::Kind::kBoundary : LabelEdit::Kind::kLabel;
      break;
    }
    default:
      return false;
  }
  return in.remaining() == 0;
}

std::string EncodeRecord(const JournalRecord& record) {
  std::string out;
  PutU32(out, TypeOf(record.type));
  PutU32(out, 0);  // length, patched below
  EncodePayload(record, out);
  const auto length = static_cast<std::uint32_t>(out.size() - 8);
  std::string patch;
  PutU32(patch, length);
  out.replace(4, 4, patch);
  PutU32(out, io::Crc32c(out));
  return out;
}

std::string EncodeHeader(const std::string& take_id, const std::vector<BaseFile>& base) {
  nlohmann::ordered_json files = nlohmann::ordered_json::array();
  for (const BaseFile& file : base) {
    if (file.exists)
      files.push_back({{"file", file.file}, {"bytes", file.bytes}, {"crc32c", file.crc32c}});
    else
      files.push_back({{"file", file.file}, {"missing", true}});
  }
  const nlohmann::ordered_json header{{"format", "facecap-studio-journal"}, {"version", kVersion}, {"take_id", take_id},
                                      {"created_utc", core::UtcNow()}, {"base", std::move(files)}};
  const std::string json = header.dump();
  std::string out(kMagic, sizeof kMagic);
  PutU32(out, kVersion);
  PutU32(out, static_cast<std::uint32_t>(json.size()));
  out += json;
  PutU32(out, io::Crc32c(out));
  return out;
}

[[noreturn]] void ThrowErrno(const std::string& what, const fs::path& path, int error_number) {
  throw IoError(fmt::format("{} {}: {}", what, path.string(), std::strerror(error_number)));
}

void WriteAll(int fd, std::string_view bytes, const fs::path& path) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowErrno("cannot write the unsaved-edits journal", path, errno);
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

void SyncFolder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // the file itself is synced; the folder entry is the best effort
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

std::vector<BaseFile> FingerprintFiles(const fs::path& session_dir, const std::vector<fs::path>& files) {
  std::vector<BaseFile> base;
  for (const fs::path& path : files) {
    BaseFile file;
    file.file = path.lexically_relative(session_dir).generic_string();
    std::error_code error;
    file.exists = fs::is_regular_file(path, error);
    if (file.exists) {
      std::ifstream in(path, std::ios::binary);
      if (!in) throw IoError("cannot read " + path.string() + " to fingerprint it");
      std::string chunk(1 << 20, '\0');
      std::uint32_t crc = 0;
      while (in) {
        in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
        const auto got = static_cast<std::size_t>(in.gcount());
        crc = io::Crc32c(std::string_view(chunk.data(), got), crc);
        file.bytes += got;
      }
      if (in.bad()) throw IoError("cannot read " + path.string() + " to fingerprint it");
      file.crc32c = crc;
    }
    base.push_back(std::move(file));
  }
  return base;
}

std::string DescribeBaseMismatch(const std::vector<BaseFile>& journal, const std::vector<BaseFile>& disk) {
  for (const BaseFile& then : journal) {
    const auto now = std::find_if(disk.begin(), disk.end(), [&](const BaseFile& f) { return f.file == then.file; });
    if (now == disk.end()) return then.file + " is no longer one of the take's files";
    if (then == *now) continue;
    if (!now->exists) return then.file + " has been removed since";
    if (!then.exists) return then.file + " did not exist then and does now";
    if (now->bytes == then.bytes) return fmt::format("{} has changed since (same size, other content)", then.file);
    return fmt::format("{} has changed since ({} bytes now, {} then)", then.file, now->bytes, then.bytes);
  }
  for (const BaseFile& now : disk)
    if (std::none_of(journal.begin(), journal.end(), [&](const BaseFile& f) { return f.file == now.file; }))
      return now.file + " was not one of the take's files then";
  return {};
}

void JournalStackState::Apply(const JournalRecord& record) {
  if (!consistent) return;
  const auto fail = [&](std::string why) {
    consistent = false;
    problem = std::move(why);
  };
  switch (record.type) {
    case JournalRecord::Type::kPush:
      if (record.position < 0 || record.position > count)
        return fail(fmt::format("a command pushed at position {} of a stack of {}", record.position, count));
      if (record.in_base && clean_seen_) return fail("a command of the base files after the clean point");
      // QUndoStack::push drops the commands above the current index; a clean point among them
      // becomes unreachable (clean index −1), its commands still in the files.
      if (clean >= 0 && clean > record.position) {
        removed_ = clean - record.position;
        diverged_ = record.position;
        clean = -1;
      } else if (clean < 0 && record.position < diverged_) {
        removed_ += diverged_ - record.position;
        diverged_ = record.position;
      }
      count = record.position + 1;
      index = count;
      break;
    case JournalRecord::Type::kClean:
      clean = index;
      removed_ = 0;
      clean_seen_ = true;
      break;
    case JournalRecord::Type::kIndex:
      if (record.position < 0 || record.position > count)
        return fail(fmt::format("an undo to index {} of a stack of {}", record.position, count));
      index = record.position;
      break;
  }
  Update();
}

void JournalStackState::Update() {
  unsaved = clean >= 0 ? std::abs(index - clean) : removed_ + std::abs(index - diverged_);
}

JournalStackState EditJournalContents::State() const {
  JournalStackState state;
  for (const JournalRecord& record : records) state.Apply(record);
  return state;
}

EditJournalContents ParseEditJournal(std::string_view bytes, const std::string& source_name) {
  EditJournalContents contents;
  contents.file_bytes = bytes.size();
  if (bytes.size() < kHeaderFixed + 4 || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw FormatError::AtByte(source_name, 0, "a facecap studio journal (magic \"FCEDIT\\r\\n\")");
  const std::uint32_t version = GetU32(bytes.data() + 8);
  if (version > kVersion)
    throw FormatError::AtByte(source_name, 8, fmt::format("journal version <= {} (this one is {}: written by a newer facecap)", kVersion, version));
  const std::uint32_t json_bytes = GetU32(bytes.data() + 12);
  if (json_bytes > bytes.size() - kHeaderFixed - 4) throw FormatError::AtByte(source_name, 12, "a header that fits in the file (torn header)");
  const std::size_t header_end = kHeaderFixed + json_bytes;
  if (GetU32(bytes.data() + header_end) != io::Crc32c(bytes.substr(0, header_end)))
    throw FormatError::AtByte(source_name, header_end, "the header's CRC-32C");
  try {
    const auto header = nlohmann::json::parse(bytes.substr(kHeaderFixed, json_bytes));
    contents.take_id = header.at("take_id").get<std::string>();
    contents.created_utc = header.value("created_utc", "");
    for (const auto& item : header.at("base")) {
      BaseFile file;
      file.file = item.at("file").get<std::string>();
      file.exists = !item.value("missing", false);
      if (file.exists) {
        file.bytes = item.at("bytes").get<std::uint64_t>();
        file.crc32c = item.at("crc32c").get<std::uint32_t>();
      }
      contents.base.push_back(std::move(file));
    }
  } catch (const nlohmann::json::exception& error) {
    throw FormatError::AtByte(source_name, kHeaderFixed, std::string("the journal's JSON header: ") + error.what());
  }
  std::size_t pos = header_end + 4;
  contents.valid_bytes = pos;
  while (pos < bytes.size()) {
    if (bytes.size() - pos < kRecordOverhead) {
      contents.stop_reason = fmt::format("torn record at byte {} ({} bytes left)", pos, bytes.size() - pos);
      break;
    }
    const std::uint32_t type = GetU32(bytes.data() + pos);
    const std::uint32_t length = GetU32(bytes.data() + pos + 4);
    if (length > bytes.size() - pos - kRecordOverhead) {
      contents.stop_reason = fmt::format("torn record at byte {} (length {} runs past the end)", pos, length);
      break;
    }
    if (GetU32(bytes.data() + pos + 8 + length) != io::Crc32c(bytes.substr(pos, 8 + length))) {
      contents.stop_reason = fmt::format("checksum mismatch in the record at byte {}", pos);
      break;
    }
    JournalRecord record;
    if (type != kTypePush && type != kTypeClean && type != kTypeIndex) {
      pos += kRecordOverhead + length;  // a later version's record kind: skipped
      contents.valid_bytes = pos;
      continue;
    }
    if (!DecodePayload(type, bytes.substr(pos + 8, length), record)) {
      contents.stop_reason = fmt::format("record at byte {} does not parse", pos);
      break;
    }
    contents.last_unix_ms = record.unix_ms;
    contents.records.push_back(std::move(record));
    pos += kRecordOverhead + length;
    contents.valid_bytes = pos;
  }
  return contents;
}

EditJournalContents ReadEditJournal(const fs::path& path) { return ParseEditJournal(io::ReadFileBytes(path), path.string()); }

JournalProbe ProbeEditJournal(const fs::path& take_dir) {
  JournalProbe probe;
  probe.path = take_dir / kEditJournalFileName;
  std::error_code error;
  probe.exists = fs::exists(probe.path, error);
  if (!probe.exists) return probe;
  probe.in_use = EditJournalInUse(probe.path);
  if (probe.in_use) return probe;
  try {
    probe.contents = ReadEditJournal(probe.path);
  } catch (const Error& e) {
    probe.problem = e.what();
  }
  return probe;
}

bool EditJournalInUse(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool busy = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return busy;
}

std::unique_ptr<EditJournalWriter> EditJournalWriter::Create(const fs::path& path, const std::string& take_id,
                                                             const std::vector<BaseFile>& base,
                                                             const std::vector<JournalRecord>& records) {
  const fs::path temporary = path.string() + ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) ThrowErrno("cannot create the unsaved-edits journal", temporary, errno);
  std::unique_ptr<EditJournalWriter> writer(new EditJournalWriter(path, fd));
  // The lock moves with the file through the rename (it belongs to the open file, not the name).
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) ThrowErrno("cannot lock the unsaved-edits journal", temporary, errno);
  std::string bytes = EncodeHeader(take_id, base);
  for (const JournalRecord& record : records) bytes += EncodeRecord(record);
  WriteAll(fd, bytes, temporary);
  if (::fdatasync(fd) != 0) ThrowErrno("cannot sync the unsaved-edits journal", temporary, errno);
  if (::rename(temporary.c_str(), path.c_str()) != 0) ThrowErrno("cannot rename the unsaved-edits journal into", path, errno);
  SyncFolder(path.parent_path());
  writer->records_ = records.size();
  return writer;
}

EditJournalWriter::~EditJournalWriter() { Close(); }

void EditJournalWriter::Append(const JournalRecord& record) {
  if (fd_ < 0) throw IoError("the unsaved-edits journal " + path_.string() + " is closed after an earlier error");
  const auto start = std::chrono::steady_clock::now();
  const std::string bytes = EncodeRecord(record);
  try {
    WriteAll(fd_, bytes, path_);
    if (::fdatasync(fd_) != 0) ThrowErrno("cannot sync the unsaved-edits journal", path_, errno);
  } catch (...) {
    Close();
    throw;
  }
  ++records_;
  last_append_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

void EditJournalWriter::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void EditJournalWriter::Remove() {
  Close();
  std::error_code error;
  fs::remove(path_, error);
  SyncFolder(path_.parent_path());
}

}  // namespace facecap::viewer

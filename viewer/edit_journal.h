#pragma once
// The studio's crash journal of unsaved edits, `takes/<take-id>/studio_unsaved.fcj` (plain C++,
// no Qt). While a take has unsaved changes, every change of its undo stack is appended here and
// fdatasync'd before the studio goes on, so a crash or a kill loses nothing the user saw done. A
// save, or a discard, removes the file; reopening a take that has one offers to replay it.
//
// The journal describes the undo stack, not the take: replaying its records onto a fresh stack
// over the files on disk (its "base") gives back the same commands, the same clean point and the
// same current index, hence the same samples and labels, still unsaved and undoable.
//
// File format, version 1. Integers little-endian, floats and doubles IEEE-754 stored bit for bit
// (NaN payloads included), strings as u32 length + UTF-8 bytes.
//
//   header
//     0   8   magic "FCEDIT\r\n"
//     8   4   u32 format version (1)
//     12  4   u32 N = length of the JSON text
//     16  N   JSON {"format":"facecap-studio-journal","version":1,"take_id","created_utc",
//                   "base":[{"file" (session-relative),"bytes","crc32c"} | {"file","missing":true}]}
//     16+N 4  u32 CRC-32C of bytes [0, 16+N)
//   records, back to back
//     0   4   u32 type: 0x48535550 "PUSH", 0x4E454C43 "CLEN", 0x58444E49 "INDX"
//     4   4   u32 L = payload length
//     8   L   payload, starting with i64 unix_ms (when the change was made)
//     8+L 4   u32 CRC-32C of the 8+L bytes before it
//   PUSH: i64 unix_ms, i64 position (the stack index it is pushed at: commands above it are
//         dropped, as QUndoStack does), u32 flags (bit 0: already in the base files, push without
//         applying it), u32 kind, string text, then by kind
//         1 marker edit: block before, block after; a block is u32 M, M × i32 marker, i64 first,
//                        i64 frames, frames × 3M f32 positions, frames × M u8 flags
//         2 trim:        i64 first, i64 end (rows of the take it was applied to)
//         3 label edit:  u32 op (0 boundary, 1 label), string tier, i32 interval,
//                        f64 old_s, f64 new_s, string old_label, string new_label;
//                        or u32 op 2 (any other kind: add/remove boundary, tiers, points),
//                        string LabelEditToJson(edit) — doubles in JSON round-trip exactly
//   CLEN: i64 unix_ms — the stack's clean point is here (the state of the base files)
//   INDX: i64 unix_ms, i64 index — undo/redo moved the stack to `index`
//
// A new journal starts with the whole stack: the commands below the clean point flagged "in the
// base", CLEN, the commands above it, INDX. A reader keeps every complete record whose checksum
// holds and stops at the first torn or corrupt one (a kill mid-append leaves at most one torn
// record, the change that was not yet acknowledged), like the recorder's journal
// (acquisition/recorder/journal.h) whose CRC-32C it shares.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "viewer/label_history.h"
#include "viewer/sample_block.h"
#include "viewer/take_trim.h"

namespace facecap::viewer {

inline constexpr const char* kEditJournalFileName = "studio_unsaved.fcj";

// One file the journal's edits were made over: its size and CRC-32C, or that it did not exist.
struct BaseFile {
  std::string file;  // session-relative
  bool exists = false;
  std::uint64_t bytes = 0;
  std::uint32_t crc32c = 0;
  bool operator==(const BaseFile&) const = default;
};
// Fingerprints `files` (absolute), named relative to `session_dir`. Throws IoError when one exists
// but cannot be read. Reads every byte (≈ 1 GB/s of CRC): run it off the UI thread.
std::vector<BaseFile> FingerprintFiles(const std::filesystem::path& session_dir, const std::vector<std::filesystem::path>& files);
// "" when `journal` and `disk` name the same files with the same content, else which file differs
// and how ("takes/x/markers.c3d has changed (41 280 bytes, was 41 312)").
std::string DescribeBaseMismatch(const std::vector<BaseFile>& journal, const std::vector<BaseFile>& disk);

struct JournalCommand {
  enum class Kind : std::uint32_t { kMarkerEdit = 1, kTrim = 2, kLabelEdit = 3 };
  Kind kind = Kind::kMarkerEdit;
  std::string text;  // the undo stack's text for it
  SampleBlock before, after;  // kMarkerEdit
  TrimRange trim;             // kTrim
  LabelEdit label;            // kLabelEdit
};

struct JournalRecord {
  enum class Type { kPush, kClean, kIndex };
  Type type = Type::kPush;
  std::int64_t unix_ms = 0;
  std::int64_t position = 0;   // kPush: where it is pushed; kIndex: the new index
  bool in_base = false;        // kPush
  JournalCommand command;      // kPush
};

// What QUndoStack would hold after these records, without building a command: the count, index
// and clean index, and how many commands the state is away from the base files (`unsaved`).
struct JournalStackState {
  std::int64_t count = 0, index = 0, clean = 0;
  std::int64_t unsaved = 0;
  // False with `problem` when the records cannot be replayed (a push past the end, an index out
  // of range, a command "in the base" after the clean point).
  bool consistent = true;
  std::string problem;
  void Apply(const JournalRecord& record);

 private:
  std::int64_t removed_ = 0, diverged_ = 0;  // commands of the base dropped when clean became unreachable
  bool clean_seen_ = false;
  void Update();
};

struct EditJournalContents {
  std::string take_id, created_utc;
  std::vector<BaseFile> base;
  std::vector<JournalRecord> records;
  std::uint64_t file_bytes = 0, valid_bytes = 0;
  std::string stop_reason;  // empty when the file ends after a complete record
  std::int64_t last_unix_ms = 0;  // the newest record's time (the header's when there is none)
  JournalStackState State() const;
};

// Throws FormatError (file, byte) when the header is unusable; damage after it ends the read
// cleanly (stop_reason). IoError when unreadable.
EditJournalContents ReadEditJournal(const std::filesystem::path& path);
EditJournalContents ParseEditJournal(std::string_view bytes, const std::string& source_name);
// True while a writer (in any process) holds the file: it keeps an exclusive flock, which the
// kernel drops when the process dies.
bool EditJournalInUse(const std::filesystem::path& path);

// What a take folder's journal holds, looked at when the take is opened (off the UI thread).
struct JournalProbe {
  std::filesystem::path path;
  bool exists = false;
  bool in_use = false;                          // another studio holds it: not read
  std::optional<EditJournalContents> contents;  // when it was read
  std::string problem;                          // why it could not be read (header unusable)
};
JournalProbe ProbeEditJournal(const std::filesystem::path& take_dir);

// Appends records to one journal, each written and fdatasync'd before Append returns. Holds an
// exclusive flock on the file while it lives.
class EditJournalWriter {
 public:
  // Writes a complete new journal with `records` into `path`.tmp, syncs it and renames it over
  // `path` (an existing file is replaced only as a whole), then syncs the folder. Throws IoError.
  static std::unique_ptr<EditJournalWriter> Create(const std::filesystem::path& path, const std::string& take_id,
                                                   const std::vector<BaseFile>& base,
                                                   const std::vector<JournalRecord>& records);
  ~EditJournalWriter();
  EditJournalWriter(const EditJournalWriter&) = delete;
  EditJournalWriter& operator=(const EditJournalWriter&) = delete;

  // Writes and fdatasyncs one record. Throws IoError (the journal is then closed; what was
  // appended before stays readable).
  void Append(const JournalRecord& record);
  // Closes the file (keeping it) or closes and removes it (then syncs the folder).
  void Close();
  void Remove();

  const std::filesystem::path& path() const { return path_; }
  std::uint64_t records() const { return records_; }
  double last_append_ms() const { return last_append_ms_; }  // write + fdatasync of the last record

 private:
  EditJournalWriter(std::filesystem::path path, int fd) : path_(std::move(path)), fd_(fd) {}
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t records_ = 0;
  double last_append_ms_ = 0.0;
};

}  // namespace facecap::viewer

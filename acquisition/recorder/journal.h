#pragma once
// The crash-safe journal of one take (`takes/<take-id>/journal.fcj`): every frame the recorder
// receives is appended here first, so a crash, a kill or a full disk loses at most the frames of
// the last flush interval. markers.c3d and take.json are derived from it (TakeRecorder::Finish or
// RecoverSession), and the journal is kept beside them as the raw record of what arrived.
//
// File format, version 1. All integers little-endian; floats IEEE-754 binary32 stored bit for bit
// (NaN payloads included), so a round trip is bit-exact.
//
//   file header
//     0   8   magic "FCJRNL\r\n" (the CR LF catches text-mode transfers)
//     8   4   u32 format version (1)
//     12  4   u32 N = length of the JSON text
//     16  N   UTF-8 JSON object: {"format":"facecap-journal","version":1,
//               "stream":{"rate_hz","unlabelled","marker_names":[…],
//                         "analog":[{"name","unit","rate_hz","device_id"}]},
//               "metadata":{…take facts, opaque to the journal…}, "created_utc":"…",
//               "audio":{"rate_hz","channels","channel_names":[…],"source"}   (takes with audio)}
//     16+N 4  u32 CRC-32C of bytes [0, 16+N)
//   records, back to back until the end of the file
//     0   4   u32 type: 0x4D415246 "FRAM" frame, 0x544E5645 "EVNT" event, 0x49445541 "AUDI" audio
//             block, 0x534F4C43 "CLOS" closed, 0x44414548 "HEAD" a copy of the header's JSON
//     4   4   u32 L = payload length (<= JournalReadOptions::max_record_bytes)
//     8   L   payload
//     8+L 4   u32 CRC-32C (Castagnoli) of the 8+L bytes before it (type, length and payload)
//   FRAM payload
//     u32 frame_number, i64 timestamp_us, i64 received_ns,
//     u32 P, P × f32 positions;   u32 R, R × f32 residuals;
//     u32 U, U × {f32 x, f32 y, f32 z, f32 residual, u32 id}             (unlabelled points)
//     u32 A, A × {u32 device_id, u32 first_sample, u32 channel_count, u32 samples_per_channel,
//                 u32 S, S × f32 samples}                                 (analog blocks)
//     u32 T, T × {u32 kind, u32 hi, u32 lo}                               (timecodes)
//   EVNT payload: u32 kind (SourceEvent::Kind), i64 received_ns, u32 K, K bytes of text
//   AUDI payload: u64 first_sample (the source's running sample counter), i64 host_ns (capture
//                 time of the block's first sample, CLOCK_MONOTONIC), u32 C channels (1..256),
//                 u32 F, F × C f32 samples, interleaved
//   CLOS payload: u64 frames appended, u64 events appended (written once, by Close)
//   HEAD payload: the header's JSON text, byte for byte (the writer's first record, so a damaged
//                 header costs nothing; readers of version 1 without it skip it as unknown)
//
// Audio recorded beside the markers goes through the same records, the same flusher and the same
// fdatasync as the frames, so a crash loses at most the last flush interval of either.
//
// A reader accepts every complete record whose checksum holds. A record that is corrupt (bad
// checksum, impossible length, payload that does not parse) costs only its own bytes: reading
// resynchronises on the next record of a known type whose checksum holds, and the skipped stretch
// is reported (JournalContents::skipped). When no intact record follows, the rest is a torn tail
// (the crash case) and reading stops there. A damaged header (bad checksum, length or magic) is
// rebuilt from its HEAD copy; a journal without one (older writers) uses the header's text as
// read, checked against the frames, or else what the frames say (rate from their numbers and
// timestamps, markers by count). Records of unknown type with a valid checksum are skipped so
// later versions can add kinds. A journal without a CLOS record was not closed (crash).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "acquisition/audio/audio_source.h"
#include "acquisition/frame.h"
#include "acquisition/marker_source.h"
#include "core/io/byte_codec.h"

namespace facecap::acq {

inline constexpr const char* kJournalFileName = "journal.fcj";

// CRC-32C (Castagnoli) of the records: core/io/byte_codec.h's.
using io::Crc32c;

// The audio input of a take, as its journal header records it.
struct JournalAudio {
  AudioFormat format;   // rate, channels, channel names
  std::string source;   // e.g. "pulse://fcsink.monitor"
};

struct JournalOptions {
  // Longest time appended data may sit in memory before it is written and fdatasync'd (ms, > 0).
  int flush_interval_ms = 250;
  // Buffered bytes that trigger an early flush (bounds memory when frames are large; > 0).
  std::size_t flush_bytes = 4u << 20;
  // Throws OptionsError naming the field.
  void Check() const;
};

// Writes one journal. Created with O_EXCL: an existing file is never overwritten (IoError); an
// exclusive flock marks it live until the writer is destroyed or its process dies.
// Append/AppendEvent/Close must be called from one thread (the recorder's feeding thread); a
// private flusher thread writes and fdatasyncs the buffer every flush_interval_ms, so a stalled
// stream still reaches the disk on time and the feeding thread never waits for the disk.
// Write errors (ENOSPC, EFBIG from RLIMIT_FSIZE — SIGXFSZ is blocked around every write so it is
// an error, not a kill — EIO…) stop the journal: the next Append/AppendEvent/Flush/Close throws an
// IoError saying the take stopped and the journal is intact up to its last complete record.
class JournalWriter {
 public:
  // Creates `path` and writes + syncs the header. Throws IoError (exists, cannot create/write),
  // OptionsError (bad options).
  // `audio`: the take also records audio (AppendAudio); its format goes into the header.
  JournalWriter(const std::filesystem::path& path, const StreamDescription& description,
                const nlohmann::ordered_json& metadata, JournalOptions options = {},
                const std::optional<JournalAudio>& audio = std::nullopt);
  // Without Close(): writes and syncs what is buffered (no CLOS record: the take reads as
  // interrupted and RecoverSession finalises it). Never throws.
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;

  // Buffers one record (no disk I/O on this thread). Throws IoError once the journal has failed.
  void Append(const Frame& frame);
  void AppendEvent(const SourceEvent& event);
  // Buffers one audio block (the writer must have been made with `audio`, and the block must have
  // its channel count). Throws IoError once the journal has failed.
  void AppendAudio(const AudioBlock& block);
  // Writes and fdatasyncs everything appended so far, now. Throws IoError.
  void Flush();
  // Appends the CLOS record, flushes, closes the file. Idempotent. Throws IoError.
  void Close();

  const std::filesystem::path& path() const { return path_; }
  std::uint64_t frames_appended() const { return frames_appended_; }
  // Frames known to be on disk (written and fdatasync'd). Safe to read from any thread.
  std::uint64_t durable_frames() const { return durable_frames_.load(std::memory_order_acquire); }
  // Audio samples (per channel) appended, and of those on disk; the latter safe from any thread.
  std::uint64_t audio_samples_appended() const { return audio_samples_appended_; }
  std::uint64_t durable_audio_samples() const { return durable_audio_.load(std::memory_order_acquire); }
  // True once a write failed; the message is what Append will throw.
  bool failed() const { return failed_.load(std::memory_order_acquire); }

 private:
  void FlusherLoop();
  void FlushNow();                  // swaps the buffer out and writes it; throws IoError
  void ThrowIfFailed() const;
  void StopFlusher();
  [[noreturn]] void Fail(const std::string& what, int error_number);

  std::filesystem::path path_;
  JournalOptions options_;
  int fd_ = -1;
  bool closed_ = false;
  std::uint64_t frames_appended_ = 0;  // feeding thread only
  std::uint64_t events_appended_ = 0;
  std::uint64_t audio_samples_appended_ = 0;
  int audio_channels_ = 0;             // 0: the take records no audio
  std::string scratch_;                // encoding buffer, feeding thread only

  std::mutex io_mutex_;                // serialises writes to fd_
  mutable std::mutex buffer_mutex_;    // guards pending_, pending_frames_, failure_message_, stop_
  std::condition_variable wake_;
  std::string pending_;
  std::uint64_t pending_frames_ = 0;   // frames_appended_ as of the end of pending_
  std::uint64_t pending_audio_ = 0;    // audio_samples_appended_ as of the end of pending_
  bool stop_ = false;
  std::string failure_message_;
  std::atomic<bool> failed_{false};
  std::atomic<std::uint64_t> durable_frames_{0};
  std::atomic<std::uint64_t> durable_audio_{0};
  std::thread flusher_;
};

struct JournalReadOptions {
  // Largest record payload accepted; a longer length field is treated as corruption (bytes).
  std::uint32_t max_record_bytes = 64u << 20;
};

// A damaged stretch the reader skipped: bytes [begin, end) up to the next intact record.
struct JournalSkip {
  std::uint64_t begin = 0, end = 0;
  std::uint64_t records = 0;  // records in it whose framing could be followed (at least 1)
  std::string reason;         // what was wrong at `begin`
};

struct JournalContents {
  StreamDescription description;
  nlohmann::ordered_json metadata;  // as given to the writer
  std::string created_utc;
  std::vector<Frame> frames;        // in file order
  std::vector<SourceEvent> events;
  std::optional<JournalAudio> audio;     // the header's audio input, when the take recorded audio
  std::vector<AudioBlock> audio_blocks;  // in file order
  bool closed = false;              // a CLOS record was read
  std::uint64_t file_bytes = 0;
  std::uint64_t valid_bytes = 0;    // end of the last record whose checksum held
  std::vector<JournalSkip> skipped;  // damaged stretches, in file order
  // Empty when the header was intact; otherwise what it was rebuilt from.
  std::string header_repair;
  // Empty when the whole file read cleanly; otherwise, for people, everything that was not: the
  // header repair, the skipped stretches (bytes, records, where and why) and why reading stopped
  // at valid_bytes ("torn record at byte 1234: …", "checksum mismatch in record at byte …").
  std::string stop_reason;

  std::uint64_t skipped_bytes() const;
  std::uint64_t skipped_records() const;
  // For a take's history: skipped_bytes, skipped_records, skipped_ranges, header_repair (only
  // those that apply; an empty object for an undamaged journal).
  nlohmann::json DamageDetails() const;
};

// Reads every complete, valid record. Throws IoError (unreadable) or FormatError (file, byte) only
// when nothing tells the stream (no intact header, no copy, no frames to rebuild it from) or the
// header is intact but of another version; other damage is skipped and reported.
JournalContents ReadJournal(const std::filesystem::path& path, const JournalReadOptions& options = {});
JournalContents ParseJournal(std::string_view bytes, const std::string& source_name,
                             const JournalReadOptions& options = {});
// True when the file's last bytes are a valid CLOS record (cheap: reads only the tail).
bool JournalIsClosed(const std::filesystem::path& path);
// True while a JournalWriter in any process has the file open (it holds an flock, which the
// kernel drops when that process dies, so a crashed recording never reads as live).
bool JournalIsInUse(const std::filesystem::path& path);

}  // namespace facecap::acq

#pragma once
// Records one take into a session folder without ever losing a frame it received: frames go to
// the take's journal first (acquisition/recorder/journal.h, synced every flush interval), and only
// Finish() turns the journal into the session layout's markers.c3d + take.json
// (docs/session-layout.md) and registers the take in the catalog. When a recording dies (crash,
// kill, power loss, full disk) RecoverSession() finalises every take from its journal instead.
//
// Take folder after Finish/RecoverSession:
//   journal.fcj               the raw record of every frame received (kept; it is the source)
//   markers.c3d               labelled markers (float storage, frame numbers from 1) + analog
//   markers_unlabelled.c3d    unlabelled points as tracks U<id>, when the stream had any
//   recording.wav             the audio recorded beside the markers (float 32, every channel of
//                             the audio input), when the take had one; take.json audio_file names it
//   take.json                 docs/session-layout.md keys plus dropped_frame_count,
//                             tracker_first_frame, events, recovered, journal_stop_reason, warnings
//
// Rows: row r of markers.c3d is tracker frame (first received frame number + r). Frame numbers
// the tracker skipped become all-missing rows (listed in take.json dropped_frames, 0-based), so
// time stays right; repeated or out-of-order frame numbers are kept in frame-number order, a
// repeat of an already filled row is counted as a duplicate (still in the journal).
// A jump of the frame number by more than max_gap_frames (either way: a wild number, a counter
// that restarted or wrapped) is not believed: the frames after it follow on after the gap the
// host clock measured between the two frames (at most max_gap_frames missing rows), numbered
// from there; take.json gets a "frame-jump" event and a warning saying where.
//
// Limits (a hostile or broken source must not make a take need memory out of proportion to what
// it delivered): Begin refuses a stream description that breaks DescriptionProblem's rules
// (marker_source.h: frame and analog rates, label and channel counts); a take stops once its
// journal reaches max_take_bytes; finalising reads at most that much of a journal and sizes the
// take's rows within kTakeRowBytesPerJournalByte times it (a take that would need more keeps its
// first rows, with a warning; the rest stays in the journal).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "acquisition/frame.h"
#include "acquisition/marker_source.h"
#include "acquisition/recorder/journal.h"
#include "acquisition/recorder/take_audio.h"
#include "core/progress.h"
#include "core/take_info.h"

namespace facecap::acq {

// What is being recorded is a core::TakeInfo (take id, sentence, prompt, emotion, take number,
// notes, and audio_file/timecode_fps when known); Begin stores it in the journal header so
// recovery can rebuild take.json, and Finish completes it with what the journal holds.
using core::TakeInfo;

// Where a take's own audio recording goes, relative to the take folder.
inline constexpr const char* kTakeRecordingFileName = "recording.wav";

// max_gap_frames = 0: this many seconds of frames at the stream's rate.
inline constexpr double kDefaultMaxGapSeconds = 10.0;
// A take's rows in memory (markers, unlabelled tracks, analog, and markers.c3d as it is written)
// take about twice the bytes of the journal records they come from, more with missing rows.
inline constexpr std::uint64_t kTakeRowBytesPerJournalByte = 4;
// Room for a journal's header (stream description, take record) beyond max_take_bytes of records.
inline constexpr std::uint64_t kJournalHeaderAllowance = 2u << 20;

struct RecorderOptions {
  JournalOptions journal;
  TakeAudioOptions audio;      // how journalled audio blocks become recording.wav
  bool update_catalog = true;  // register finalised takes in <session>/catalog.sqlite
  // The longest run of skipped frame numbers recorded as missing rows; a larger jump is not
  // believed (see "Rows" above). Frames, >= 0; 0 = kDefaultMaxGapSeconds of frames.
  std::int64_t max_gap_frames = 0;
  // The per-take limit (bytes of journal records, >= 1 MiB): a live take ends when its journal
  // would pass it, keeping every frame before (256 MiB ≈ 10 min of 29 markers at 120 Hz with
  // stereo 48 kHz audio, over an hour without audio). Finalising reads at most this much of a
  // journal (plus its header) and gives the take's rows at most kTakeRowBytesPerJournalByte times
  // it, so it needs at most about 6 × max_take_bytes in all.
  std::uint64_t max_take_bytes = 256ull << 20;
  void Check() const;  // throws OptionsError naming the field
};

// Receive→journal latency over the frames of the current take (ms, host monotonic clock).
struct RecorderStats {
  std::uint64_t frames = 0;
  double p50_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;
};

// What finalising a take produced.
struct TakeSummary {
  std::string take_id;
  std::filesystem::path take_dir;
  std::int64_t frames_received = 0;   // complete frame records in the journal
  std::int64_t rows = 0;              // rows in markers.c3d
  std::int64_t dropped_frames = 0;    // rows without a received frame
  std::int64_t duplicate_frames = 0;  // records whose row was already filled
  double duration_s = 0.0;
  bool recovered = false;             // finalised by RecoverSession
  bool journal_closed = false;        // the journal had its CLOS record
  std::string journal_stop_reason;    // why reading stopped early (torn tail…), empty when clean
  std::vector<std::string> warnings;  // e.g. analog not storable, catalog not updated
  std::int64_t audio_samples = 0;     // samples (per channel) in recording.wav; 0 without audio
  std::optional<double> audio_offset_estimate_s;  // frame 0 in recording.wav by the host clock
  RecorderStats stats;                // receive → journal latency (TakeRecorder::Finish only)
};


// Not thread-safe: Begin/Add/AddEvent/Finish are called from one thread (the one pulling frames
// from the MarkerSource). stats() and durable_frames() may be read from that thread only too,
// except durable_frames(), which is safe from any thread.
class TakeRecorder {
 public:
  explicit TakeRecorder(RecorderOptions options = {});  // throws OptionsError
  // A take that was begun but not finished keeps its journal synced (no CLOS record) so
  // RecoverSession finalises it; nothing is thrown.
  ~TakeRecorder();
  TakeRecorder(const TakeRecorder&) = delete;
  TakeRecorder& operator=(const TakeRecorder&) = delete;

  // Creates <session_dir>/takes/<take_id>/ and its journal. `info.rate_hz` and `info.frames` are
  // set from the stream. Throws OptionsError (bad take id, a description facecap cannot record —
  // DescriptionProblem names the field —, a take already in progress) before anything is created,
  // or IoError (the take already exists — never overwritten — or the folder/journal cannot be
  // created).
  // With `audio` the take also records audio blocks (AddAudio) into the same journal.
  void Begin(const std::filesystem::path& session_dir, const TakeInfo& info, const StreamDescription& description,
             const std::optional<JournalAudio>& audio = std::nullopt);
  // Journals one frame (buffered; the disk sees it within flush_interval_ms). Throws IoError once
  // the journal cannot be written: the take has stopped, the journal holds every complete record.
  // Throws Error (and journals nothing more) once the take's journal would pass max_take_bytes.
  void Add(const Frame& frame);
  // Journals one audio block (the take must have been begun with `audio`). Throws IoError as Add.
  void AddAudio(const AudioBlock& block);
  // Journals a tracker event; an event with received_ns == 0 is stamped with the arrival time.
  // Its take time is received_ns relative to the first frame's received_ns. Throws IoError as Add.
  void AddEvent(const SourceEvent& event);
  // Closes the journal and finalises the take (markers.c3d, take.json, catalog row). Throws
  // IoError/Error when the take files cannot be written; the journal stays, so RecoverSession can
  // finish later. A catalog failure is a warning in the summary, not an error (the catalog can be
  // rebuilt from take.json).
  TakeSummary Finish();
  // Ends a take that received no frame without making it a take: closes the journal and removes
  // the take folder (journal.fcj and the folder itself), so an empty take never reaches the
  // session or its catalog. Returns false (and keeps the journal, for RecoverSession) when the
  // take has frames or the files cannot be removed.
  bool Discard();

  bool recording() const { return journal_ != nullptr; }
  std::uint64_t frames() const;          // frames added to the current take
  std::uint64_t durable_frames() const;  // of those, on disk (see JournalWriter)
  std::uint64_t audio_samples() const;   // audio samples (per channel) added to the current take
  std::uint64_t durable_audio_samples() const;  // of those, on disk; safe from any thread
  bool has_audio() const { return has_audio_; }
  RecorderStats stats() const;

 private:
  RecorderOptions options_;
  std::filesystem::path session_dir_;
  std::filesystem::path take_dir_;
  std::string take_id_;
  std::unique_ptr<JournalWriter> journal_;
  std::vector<float> latencies_ms_;
  bool has_audio_ = false;
  std::uint64_t journal_bytes_ = 0;  // records appended to the current take's journal (bytes)
  void CountJournalBytes(std::uint64_t record_bytes);  // throws Error past max_take_bytes
};

// Turns the journal of `take_dir` into markers.c3d + take.json (and a catalog row when
// `update_catalog`), from every complete record (up to the per-take limit). Throws FormatError
// when the journal cannot make a take (its header is unusable, or its frame rate is out of
// range), IoError/Error when files cannot be written.
TakeSummary FinaliseTake(const std::filesystem::path& session_dir, const std::filesystem::path& take_dir,
                         bool recovered, const RecorderOptions& options = {});

// A journal that cannot make a take is renamed to this (in its take folder), so recovery, which
// looks for journal.fcj, stops trying it; the file is kept as it was.
inline constexpr const char* kSetAsideJournalFileName = "journal.set-aside.fcj";

struct RecoverySummary {
  std::vector<TakeSummary> takes;     // takes recovered, by id
  std::vector<std::string> failures;  // takes that could not be recovered this time, with the reason
  // Takes whose journal can never make a take (FormatError: its content, not the disk): renamed
  // to kSetAsideJournalFileName, with the reason. Reported once: the next recovery skips them.
  std::vector<std::string> set_aside;
  int already_final = 0;              // takes with a closed journal, markers.c3d and take.json
};

// Finalises every take folder of the session whose journal was not closed or lacks markers.c3d or
// take.json; marks them `recovered: true` (take.json, history, catalog). Takes already finalised
// are left untouched; a journal whose content cannot make a take is set aside (see above), so
// recovery never fails the same way twice. Throws IoError only when the session folder cannot be
// listed.
RecoverySummary RecoverSession(const std::filesystem::path& session_dir, const RecorderOptions& options = {},
                               const JobControl& job = {});

}  // namespace facecap::acq

#pragma once
// One take's record, take.json in its folder (docs/session-layout.md), as a typed value: what was
// recorded, its timing and files, what the recorder saw, the per-sample flags the studio keeps
// beside markers.c3d, and the history of every stage that changed the take. The simulator, the
// recorder, prep, the studio and the CLI all read and write take.json through this type, so the
// file has one owner: keys this type does not know are kept through a load and save, a missing
// or wrongly typed field is an error naming the file and the field, and a save is atomic.
//
// The same file also names the stages of a take's life (`Stage`): one vocabulary for
// `facecap prep --stages`, take.json history, prep reports and the studio's take list.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace facecap::core {

class Take;

// Everything that can happen to a take, in the order it usually does.
enum class Stage {
  kSimulate, kRecord, kRecover, kAudioImport,                                  // how the take came to be
  kIdentify, kHeadFrame, kGaps, kFilter, kSync, kLabels, kFaps, kExport,       // prep, in pipeline order
  kPrep,                                                                       // one summary per prep run
  kStudioEdit, kStudioTrim, kStudioLabels, kStudioRevert,                      // the studio
  kOther                                                                       // a name this version does not know
};
// "simulate", "record", "recover", "audio import", "identify", "head", "gaps", "filter", "sync",
// "labels", "faps", "export", "prep", "studio edit", "studio trim", "studio labels",
// "studio revert"; kOther gives "other".
const char* ToString(Stage stage);
// The name as ToString gives it, or one older take.json files used ("head frame", "gap_fill",
// "sync fit"); nullopt for anything else.
std::optional<Stage> ParseStage(std::string_view name);

// One entry of take.json "history": {"stage": name, "utc": …, …details}.
struct HistoryEntry {
  Stage stage = Stage::kOther;
  std::string name;             // the stage name as written (differs from ToString only for kOther)
  std::string utc;              // when it happened (ISO 8601), empty in files that did not say
  nlohmann::json details = nlohmann::json::object();  // the entry's other keys
};

// An occlusion the tracker (or the simulator) reported: rows [first_frame, first_frame + frames).
struct TakeGap {
  std::string marker;
  std::int64_t first_frame = 0;  // 0-based row
  std::int64_t frames = 0;
  std::string cause;             // "occluded", "mouth", …
  bool operator==(const TakeGap&) const = default;
};

// A tracker or recorder event in take time (s from the take's first frame).
struct TakeEvent {
  double time_s = 0;
  std::string kind;  // "capture-started", "capture-stopped", "connection-lost", "reconnected", "other"
  std::string text;
  bool operator==(const TakeEvent&) const = default;
};

// A run of samples of one marker whose flags markers.c3d cannot carry (filled or edited by hand):
// rows [first, first + frames), flags as core::SampleFlag bits.
struct FlagRun {
  std::string marker;
  std::int64_t first = 0;
  std::int64_t frames = 0;
  std::uint8_t flags = 0;
  bool operator==(const FlagRun&) const = default;
};

// What the recorder knows about a take it wrote (acquisition/recorder).
struct RecordingInfo {
  std::int64_t tracker_first_frame = 0;  // the tracker's frame number of row 0
  std::int64_t dropped_frame_count = 0;
  std::int64_t duplicate_frames = 0;
  bool recovered = false;                // finalised from an interrupted journal
  std::string journal;                   // file name in the take folder
  std::uint64_t journal_bytes = 0;       // size of the journal it was built from
  bool journal_closed = false;
  std::string journal_stop_reason;
  std::vector<TakeEvent> events;
  std::vector<std::string> warnings;
  // Audio recorded with the take (the recorder's audio input): the file's sample rate and how
  // many samples it holds, and where the take's frame 0 lies in it by the host clock (s; the
  // audio source's latency makes this a few ms rough — prep's sync refines it).
  std::optional<double> audio_rate_hz;
  std::optional<std::int64_t> audio_samples;
  std::optional<double> audio_offset_estimate_s;
  bool operator==(const RecordingInfo&) const = default;
};

// The studio's saved edits: which recorded file the first save kept, and the flag runs.
struct StudioState {
  std::string original_markers;  // e.g. "markers_original.c3d"
  std::vector<FlagRun> flags;
  bool operator==(const StudioState&) const = default;
};

struct TakeInfo {
  static constexpr int kVersion = 1;  // the newest take.json version this code reads and writes

  std::string take_id;      // folder name under takes/: "<sentence-id>-<emotion>-<take number>"
  std::string sentence_id;
  std::string text;         // the prompt sentence
  std::string emotion;
  int take_number = 0;
  std::string notes;        // given when the take was recorded

  double rate_hz = 0;       // marker rate (Hz), > 0
  std::int64_t frames = 0;  // rows in markers.c3d
  std::int64_t first_frame = 1;                // C3D number of row 0
  std::optional<double> capture_start_s;       // start on the tracker's session clock
  std::optional<std::string> timecode;         // SMPTE "HH:MM:SS:FF" of row 0
  std::optional<int> timecode_fps;             // its frame rate (24, 25, 30)

  std::string markers = "markers.c3d";
  std::optional<std::string> markers_unlabelled;
  std::optional<std::string> audio_file;       // session-relative recording that holds the take

  std::vector<std::int64_t> dropped_frames;    // 0-based rows the tracker dropped
  std::vector<TakeGap> gaps;
  std::string status = "recorded";             // "recorded", later "accepted"/"rejected"
  std::optional<RecordingInfo> recording;
  std::optional<StudioState> studio;
  std::vector<HistoryEntry> history;
  nlohmann::json extra = nlohmann::json::object();  // keys this version does not know, kept

  double duration_s() const { return rate_hz > 0 ? static_cast<double>(frames) / rate_hz : 0.0; }
  // The capture the tracker made, which a take trimmed in the studio ("studio trim" history)
  // holds only part of: its frame count (frames when never trimmed), and the rows cut from its
  // start. Sync pulses and audio recordings hold the whole capture.
  std::int64_t CaptureFrames() const;
  std::int64_t TrimmedRows() const;

  // Appends {"stage", "utc" (now), …details}.
  void AddHistory(Stage stage, nlohmann::json details = nlohmann::json::object());
  // The last entry of `stage` (and, when given, whose details hold `key`), or nullptr.
  const HistoryEntry* LastEntry(Stage stage, std::string_view key = {}) const;
  HistoryEntry* LastEntry(Stage stage, std::string_view key = {});
  bool HasStage(Stage stage) const { return LastEntry(stage) != nullptr; }

  // Throws OptionsError naming the field: take_id a safe folder name (CheckTakeId), rate_hz > 0,
  // frames >= 0, take_number >= 0, timecode_fps 24/25/30, dropped rows and gaps inside the take.
  void Check() const;

  // Parses take.json text. Throws FormatError naming `source_name` and the field: not a JSON
  // object, format other than "facecap-take", a version newer than kVersion, a missing take_id,
  // rate_hz or frames, a field of the wrong type, or a record that breaks Check().
  static TakeInfo FromJsonText(std::string_view text, const std::string& source_name);
  static TakeInfo FromJson(const nlohmann::json& json, const std::string& source_name);
  // Reads and parses `path` (IoError when unreadable).
  static TakeInfo Load(const std::filesystem::path& path);
  nlohmann::ordered_json ToJson() const;
  std::string ToJsonText() const;
  // Check()s, then writes atomically (temporary file + rename; fsync unless !durable).
  void Save(const std::filesystem::path& path, bool durable = true) const;
};

// takes/<take_id>/take.json of a session folder.
std::filesystem::path TakeInfoPath(const std::filesystem::path& session_dir, const std::string& take_id);

// Throws OptionsError unless `id` is a safe single folder name: non-empty, at most 128 bytes, no
// '/', '\\', NUL or other control characters, no "..", not starting with '.'.
void CheckTakeId(const std::string& id);
// "<sentence-id>-<emotion>-<number>".
std::string MakeTakeId(const std::string& sentence_id, const std::string& emotion, int take_number);
// The one take-numbering rule, for every part that records: one more than the highest number a
// take folder of this sentence and emotion carries (so a deleted or rejected take's number is
// never given to a new take), 1 for the first.
int NextTakeNumber(const std::filesystem::path& session_dir, const std::string& sentence_id,
                   const std::string& emotion);

// The catalog status a take's history supports: "labelled" once labels were attached, "cleaned"
// once any cleaning stage (head frame, gaps, filter, a studio edit) ran, else "recorded".
std::string ProgressStatus(const TakeInfo& info);

// Flag runs of `take` that are not plain "measured" (filled or edited samples), per marker.
std::vector<FlagRun> FlagRunsOf(const Take& take);
// Sets those flags on `take` (by marker name; rows outside the take and unknown markers are
// skipped, and only present samples take a flag). Returns the samples changed.
std::int64_t ApplyFlagRuns(const std::vector<FlagRun>& runs, Take& take);

}  // namespace facecap::core

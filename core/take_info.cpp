#include "core/take_info.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_fields.h"
#include "core/io/json_text.h"
#include "core/options.h"
#include "core/take.h"
#include "core/utc_time.h"

namespace facecap::core {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr std::pair<Stage, const char*> kStageNames[] = {
    {Stage::kSimulate, "simulate"},       {Stage::kRecord, "record"},           {Stage::kRecover, "recover"},
    {Stage::kAudioImport, "audio import"}, {Stage::kIdentify, "identify"},      {Stage::kHeadFrame, "head"},
    {Stage::kGaps, "gaps"},               {Stage::kFilter, "filter"},           {Stage::kSync, "sync"},
    {Stage::kLabels, "labels"},           {Stage::kFaps, "faps"},               {Stage::kExport, "export"},
    {Stage::kPrep, "prep"},               {Stage::kStudioEdit, "studio edit"},  {Stage::kStudioTrim, "studio trim"},
    {Stage::kStudioLabels, "studio labels"}, {Stage::kStudioRevert, "studio revert"}, {Stage::kOther, "other"}};

// Names earlier versions wrote into take.json history.
constexpr std::pair<const char*, Stage> kLegacyStageNames[] = {
    {"head frame", Stage::kHeadFrame}, {"gap_fill", Stage::kGaps}, {"sync fit", Stage::kSync}};

// Keys of RecordingInfo: a take.json holding any of them was written by a recorder.
constexpr const char* kRecordingKeys[] = {"tracker_first_frame", "dropped_frame_count", "duplicate_frames", "recovered",
                                          "journal", "journal_bytes", "journal_closed", "journal_stop_reason", "events",
                                          "warnings", "audio_rate_hz", "audio_samples", "audio_offset_estimate_s"};

// Keys TakeInfo owns besides those; everything else lands in `extra`.
constexpr const char* kKnownKeys[] = {
    "format", "version", "take_id", "sentence_id", "text", "emotion", "take_number", "notes", "rate_hz", "frames",
    "first_frame", "capture_start_s", "timecode", "timecode_fps", "markers", "markers_unlabelled", "audio_file",
    "dropped_frames", "gaps", "status", "history", "studio"};

bool IsKnownKey(const std::string& key) {
  const auto is = [&](const char* k) { return key == k; };
  return std::any_of(std::begin(kKnownKeys), std::end(kKnownKeys), is) ||
         std::any_of(std::begin(kRecordingKeys), std::end(kRecordingKeys), is);
}

HistoryEntry ReadHistoryEntry(const io::JsonFields& fields) {
  HistoryEntry entry;
  entry.name = fields.RequiredString("stage", "the stage's name");
  const std::optional<Stage> stage = ParseStage(entry.name);
  entry.stage = stage.value_or(Stage::kOther);
  if (stage) entry.name = ToString(*stage);
  entry.utc = fields.String("utc");
  for (const auto& [key, value] : fields.object().items())
    if (key != "stage" && key != "utc") entry.details[key] = value;
  // The old "sync fit" entry is the fit half of the sync stage.
  if (fields.String("stage") == "sync fit" && !entry.details.contains("step")) entry.details["step"] = "fit";
  return entry;
}

std::optional<RecordingInfo> ReadRecording(const io::JsonFields& f) {
  // Recorded takes carry the journal; older or hand-written files may carry only some facts.
  if (std::none_of(std::begin(kRecordingKeys), std::end(kRecordingKeys), [&](const char* k) { return f.Find(k); }))
    return std::nullopt;
  RecordingInfo r;
  r.tracker_first_frame = f.Integer("tracker_first_frame", 0);
  r.dropped_frame_count = f.Integer("dropped_frame_count", 0);
  r.duplicate_frames = f.Integer("duplicate_frames", 0);
  r.recovered = f.Bool("recovered", false);
  r.journal = f.String("journal");
  const std::int64_t bytes = f.Integer("journal_bytes", 0);
  if (bytes < 0) f.Fail("journal_bytes", "a byte count >= 0", f.Find("journal_bytes"));
  r.journal_bytes = static_cast<std::uint64_t>(bytes);
  r.journal_closed = f.Bool("journal_closed", false);
  r.journal_stop_reason = f.String("journal_stop_reason");
  f.ForEachObject("events", [&](const io::JsonFields& e) {
    r.events.push_back({e.Number("time_s", 0.0), e.String("kind", "other"), e.String("text")});
  });
  if (const Json* warnings = f.Array("warnings"))
    for (std::size_t i = 0; i < warnings->size(); ++i) {
      if (!(*warnings)[i].is_string()) f.Fail(fmt::format("warnings[{}]", i), "a string", &(*warnings)[i]);
      r.warnings.push_back((*warnings)[i].get<std::string>());
    }
  r.audio_rate_hz = f.OptionalNumber("audio_rate_hz");
  r.audio_samples = f.OptionalInteger("audio_samples");
  r.audio_offset_estimate_s = f.OptionalNumber("audio_offset_estimate_s");
  return r;
}

}  // namespace

const char* ToString(Stage stage) {
  for (const auto& [value, name] : kStageNames)
    if (value == stage) return name;
  return "other";
}

std::optional<Stage> ParseStage(std::string_view name) {
  for (const auto& [value, text] : kStageNames)
    if (name == text && value != Stage::kOther) return value;
  for (const auto& [text, value] : kLegacyStageNames)
    if (name == text) return value;
  return std::nullopt;
}

void TakeInfo::AddHistory(Stage stage, nlohmann::json details) {
  HistoryEntry entry;
  entry.stage = stage;
  entry.name = ToString(stage);
  entry.utc = UtcNow();
  if (details.is_object()) {
    details.erase("stage");
    details.erase("utc");
    entry.details = std::move(details);
  }
  history.push_back(std::move(entry));
}

const HistoryEntry* TakeInfo::LastEntry(Stage stage, std::string_view key) const {
  for (auto it = history.rbegin(); it != history.rend(); ++it)
    if (it->stage == stage && (key.empty() || it->details.contains(key))) return &*it;
  return nullptr;
}

HistoryEntry* TakeInfo::LastEntry(Stage stage, std::string_view key) {
  return const_cast<HistoryEntry*>(static_cast<const TakeInfo&>(*this).LastEntry(stage, key));
}

std::int64_t TakeInfo::CaptureFrames() const {
  for (const HistoryEntry& entry : history)
    if (entry.stage == Stage::kStudioTrim) return entry.details.value("frames_before", frames);
  return frames;
}

std::int64_t TakeInfo::TrimmedRows() const {
  std::int64_t rows = 0;
  for (const HistoryEntry& entry : history)
    if (entry.stage == Stage::kStudioTrim) rows += entry.details.value("kept_first", std::int64_t{0});
  return rows;
}

void TakeInfo::Check() const {
  CheckTakeId(take_id);
  CheckOption(std::isfinite(rate_hz) && rate_hz > 0, "take", "rate_hz", rate_hz, "must be > 0 (the marker rate)");
  CheckOption(frames >= 0, "take", "frames", frames, "must be >= 0");
  CheckOption(take_number >= 0, "take", "take_number", take_number, "must be >= 0");
  if (timecode_fps)
    CheckOption(*timecode_fps == 24 || *timecode_fps == 25 || *timecode_fps == 30, "take", "timecode_fps", *timecode_fps,
                "must be 24, 25 or 30 (or null when the take has no timecode)");
  if (capture_start_s)
    CheckOption(std::isfinite(*capture_start_s), "take", "capture_start_s", *capture_start_s, "must be finite");
  for (const std::int64_t row : dropped_frames)
    CheckOption(row >= 0 && row < std::max<std::int64_t>(frames, 1), "take", "dropped_frames", row,
                "must be a row of the take (0 <= row < frames)");
  for (const TakeGap& gap : gaps)
    CheckOption(gap.first_frame >= 0 && gap.frames > 0 && gap.first_frame + gap.frames <= frames, "take",
                "gaps", fmt::format("{{{} from row {} for {}}}", gap.marker, gap.first_frame, gap.frames),
                "must lie inside the take's frames");
}

TakeInfo TakeInfo::FromJson(const nlohmann::json& json, const std::string& source_name) {
  if (!json.is_object())
    throw FormatError(source_name, {}, std::string("a JSON object describing a take, found ") + io::JsonTypeName(json));
  const io::JsonFields f(json, source_name, "take.json");
  if (const std::string format = f.String("format", "facecap-take"); format != "facecap-take")
    f.Fail("format", "\"facecap-take\"", f.Find("format"));
  if (const std::int64_t version = f.Integer("version", kVersion); version > kVersion || version < 1)
    throw FormatError(source_name, {},
                      fmt::format("take.json version {} (this facecap reads version {}; a newer facecap wrote it)",
                                  version, kVersion));
  TakeInfo info;
  info.take_id = f.RequiredString("take_id", "the take's id (its folder name)");
  info.sentence_id = f.String("sentence_id");
  info.text = f.String("text");
  info.emotion = f.String("emotion");
  info.take_number = static_cast<int>(std::clamp<std::int64_t>(f.Integer("take_number", 0), -1, 1 << 30));
  info.notes = f.String("notes");
  if (!f.Given("rate_hz")) f.Fail("rate_hz", "the marker rate in Hz");
  info.rate_hz = f.Number("rate_hz", 0.0);
  if (!f.Given("frames")) f.Fail("frames", "the number of rows in the take's markers");
  info.frames = f.Integer("frames", 0);
  info.first_frame = f.Integer("first_frame", 1);
  info.capture_start_s = f.OptionalNumber("capture_start_s");
  info.timecode = f.OptionalString("timecode");
  if (const auto fps = f.OptionalInteger("timecode_fps"); fps && *fps != 0) info.timecode_fps = static_cast<int>(*fps);
  info.markers = f.String("markers", "markers.c3d");
  info.markers_unlabelled = f.OptionalString("markers_unlabelled");
  info.audio_file = f.OptionalString("audio_file");
  if (info.audio_file && info.audio_file->empty()) info.audio_file.reset();
  if (const Json* rows = f.Array("dropped_frames"))
    for (std::size_t i = 0; i < rows->size(); ++i) {
      if (!(*rows)[i].is_number_integer()) f.Fail(fmt::format("dropped_frames[{}]", i), "a row number", &(*rows)[i]);
      info.dropped_frames.push_back((*rows)[i].get<std::int64_t>());
    }
  f.ForEachObject("gaps", [&](const io::JsonFields& g) {
    info.gaps.push_back({g.RequiredString("marker", "the marker's name"), g.Integer("first_frame", 0),
                         g.Integer("frames", 0), g.String("cause")});
  });
  info.status = f.String("status", "recorded");
  info.recording = ReadRecording(f);
  if (const Json* studio = f.Given("studio")) {
    if (!studio->is_object()) f.Fail("studio", "an object", studio);
    const io::JsonFields s(*studio, source_name, "take.json", "studio");
    StudioState state;
    state.original_markers = s.String("original_markers");
    s.ForEachObject("flags", [&](const io::JsonFields& run) {
      const std::int64_t flags = run.Integer("flags", 0);
      if (flags < 0 || flags > 255) run.Fail("flags", "sample flag bits 0..255", run.Find("flags"));
      state.flags.push_back({run.RequiredString("marker", "the marker's name"), run.Integer("first", 0),
                             run.Integer("frames", 0), static_cast<std::uint8_t>(flags)});
    });
    info.studio = std::move(state);
  }
  f.ForEachObject("history", [&](const io::JsonFields& entry) { info.history.push_back(ReadHistoryEntry(entry)); });
  for (const auto& [key, value] : json.items())
    if (!IsKnownKey(key)) info.extra[key] = value;
  try {
    info.Check();
  } catch (const OptionsError& error) {
    throw FormatError(source_name, {}, std::string("a valid take record: ") + error.what());
  }
  return info;
}

TakeInfo TakeInfo::FromJsonText(std::string_view text, const std::string& source_name) {
  return FromJson(io::ParseJson(text, source_name), source_name);
}

TakeInfo TakeInfo::Load(const fs::path& path) { return FromJsonText(io::ReadFileBytes(path), path.string()); }

nlohmann::ordered_json TakeInfo::ToJson() const {
  using Ordered = nlohmann::ordered_json;
  // Details are stored unordered; parse through text keeps their values exactly.
  const auto ordered = [](const Json& value) { return Ordered::parse(value.dump()); };
  Ordered json;
  json["format"] = "facecap-take";
  json["version"] = kVersion;
  json["take_id"] = take_id;
  json["sentence_id"] = sentence_id;
  json["text"] = text;
  json["emotion"] = emotion;
  json["take_number"] = take_number;
  if (!notes.empty()) json["notes"] = notes;
  json["rate_hz"] = rate_hz;
  json["frames"] = frames;
  json["first_frame"] = first_frame;
  json["capture_start_s"] = capture_start_s ? Ordered(*capture_start_s) : Ordered(nullptr);
  json["timecode"] = timecode ? Ordered(*timecode) : Ordered(nullptr);
  json["timecode_fps"] = timecode_fps ? Ordered(*timecode_fps) : Ordered(nullptr);
  json["markers"] = markers;
  if (markers_unlabelled) json["markers_unlabelled"] = *markers_unlabelled;
  json["audio_file"] = audio_file ? Ordered(*audio_file) : Ordered(nullptr);
  json["dropped_frames"] = dropped_frames;
  json["gaps"] = Ordered::array();
  for (const TakeGap& gap : gaps)
    json["gaps"].push_back({{"marker", gap.marker}, {"first_frame", gap.first_frame}, {"frames", gap.frames},
                            {"cause", gap.cause}});
  json["status"] = status;
  if (recording) {
    const RecordingInfo& r = *recording;
    json["tracker_first_frame"] = r.tracker_first_frame;
    json["dropped_frame_count"] = r.dropped_frame_count;
    json["duplicate_frames"] = r.duplicate_frames;
    json["recovered"] = r.recovered;
    json["journal"] = r.journal;
    json["journal_bytes"] = r.journal_bytes;
    json["journal_closed"] = r.journal_closed;
    json["journal_stop_reason"] = r.journal_stop_reason;
    json["events"] = Ordered::array();
    for (const TakeEvent& e : r.events) json["events"].push_back({{"time_s", e.time_s}, {"kind", e.kind}, {"text", e.text}});
    json["warnings"] = r.warnings;
    if (r.audio_rate_hz) json["audio_rate_hz"] = *r.audio_rate_hz;
    if (r.audio_samples) json["audio_samples"] = *r.audio_samples;
    if (r.audio_offset_estimate_s) json["audio_offset_estimate_s"] = *r.audio_offset_estimate_s;
  }
  if (studio) {
    Ordered runs = Ordered::array();
    for (const FlagRun& run : studio->flags)
      runs.push_back({{"marker", run.marker}, {"first", run.first}, {"frames", run.frames}, {"flags", run.flags}});
    json["studio"] = {{"original_markers", studio->original_markers}, {"flags", std::move(runs)}};
  }
  for (const auto& [key, value] : extra.items()) json[key] = ordered(value);
  json["history"] = Ordered::array();
  for (const HistoryEntry& entry : history) {
    Ordered item;
    item["stage"] = entry.stage == Stage::kOther && !entry.name.empty() ? entry.name : std::string(ToString(entry.stage));
    if (!entry.utc.empty()) item["utc"] = entry.utc;
    for (const auto& [key, value] : entry.details.items()) item[key] = ordered(value);
    json["history"].push_back(std::move(item));
  }
  return json;
}

std::string TakeInfo::ToJsonText() const {
  // Invalid UTF-8 in a recorder's warning or a tracker's event text must not make a take
  // unsavable: such bytes become U+FFFD.
  return ToJson().dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

void TakeInfo::Save(const fs::path& path, bool durable) const {
  Check();
  io::WriteFileAtomically(path, ToJsonText(), durable);
}

fs::path TakeInfoPath(const fs::path& session_dir, const std::string& take_id) {
  return session_dir / "takes" / take_id / "take.json";
}

void CheckTakeId(const std::string& id) {
  const auto reject = [&](const char* rule) {
    throw OptionsError(fmt::format("take id \"{}\" {}: a take id names one folder under takes/", id, rule));
  };
  if (id.empty()) reject("is empty");
  if (id.size() > 128) reject("is longer than 128 bytes");
  if (id.front() == '.') reject("starts with '.' (hidden, \".\" or \"..\")");
  for (const char c : id) {
    if (c == '/' || c == '\\') reject("contains a path separator");
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) reject("contains a NUL or control character");
  }
  if (id.find("..") != std::string::npos) reject("contains \"..\"");
}

std::string MakeTakeId(const std::string& sentence_id, const std::string& emotion, int take_number) {
  return fmt::format("{}-{}-{}", sentence_id, emotion, take_number);
}

int NextTakeNumber(const fs::path& session_dir, const std::string& sentence_id, const std::string& emotion) {
  const std::string prefix = sentence_id + "-" + emotion + "-";
  int highest = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(session_dir / "takes", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    int number = 0;
    const char* begin = name.data() + prefix.size();
    const char* end = name.data() + name.size();
    const auto [at, error] = std::from_chars(begin, end, number);
    if (error == std::errc() && at == end && number > 0) highest = std::max(highest, number);
  }
  return highest + 1;
}

std::string ProgressStatus(const TakeInfo& info) {
  std::string status = "recorded";
  for (const HistoryEntry& entry : info.history) {
    switch (entry.stage) {
      case Stage::kLabels: return "labelled";
      case Stage::kHeadFrame:
      case Stage::kGaps:
      case Stage::kFilter:
      case Stage::kStudioEdit: status = "cleaned"; break;
      default: break;
    }
  }
  return status;
}

std::vector<FlagRun> FlagRunsOf(const Take& take) {
  std::vector<FlagRun> runs;
  const std::int64_t frames = take.frame_count();
  for (int m = 0; m < take.marker_count(); ++m) {
    std::int64_t start = -1;
    std::uint8_t value = 0;
    for (std::int64_t f = 0; f <= frames; ++f) {
      const std::uint8_t flag = f < frames ? take.flags(f, m) : 0;
      const bool special = (flag & (kFilled | kEdited)) != 0;
      if (start >= 0 && (!special || flag != value)) {
        runs.push_back({take.marker_names[static_cast<std::size_t>(m)], start, f - start, value});
        start = -1;
      }
      if (special && start < 0) {
        start = f;
        value = flag;
      }
    }
  }
  return runs;
}

std::int64_t ApplyFlagRuns(const std::vector<FlagRun>& runs, Take& take) {
  std::int64_t changed = 0;
  for (const FlagRun& run : runs) {
    const int m = take.FindMarker(run.marker);
    if (m < 0) continue;
    const std::int64_t end = std::min(run.first + run.frames, take.frame_count());
    for (std::int64_t f = std::max<std::int64_t>(run.first, 0); f < end; ++f)
      if (take.IsPresent(f, m) && take.flags(f, m) != run.flags) {
        take.flags(f, m) = run.flags;
        ++changed;
      }
  }
  return changed;
}

}  // namespace facecap::core

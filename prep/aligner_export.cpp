#include "prep/aligner_export.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <set>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "core/io/json_fields.h"
#include "core/io/json_text.h"
#include "core/log.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/session.h"
#include "core/take_info.h"
#include "prep/pipeline.h"
#include "prep/sync_stage.h"

namespace facecap::prep {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFormat = "facecap-aligner-corpus";

std::string SafeName(const std::string& text) {
  std::string out;
  bool pending_separator = false;
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    const bool keep = (byte >= 0x80) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '-' || c == '_' || c == '.';
    if (!keep) {
      pending_separator = true;
      continue;
    }
    if (pending_separator && !out.empty()) out += '_';
    pending_separator = false;
    out += c;
  }
  // No hidden folder, no "..", no option-like name; bounded, cut at a UTF-8 character boundary.
  const auto trim = [](char c) { return c == '_' || c == '.' || c == '-'; };
  while (!out.empty() && trim(out.front())) out.erase(out.begin());
  if (out.size() > 64) {
    std::size_t cut = 64;
    while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xC0) == 0x80) --cut;
    out.resize(cut);
  }
  while (!out.empty() && trim(out.back())) out.pop_back();
  return out;
}

// The prompt as one line: MFA reads a .lab as one utterance, and a newline inside would not matter
// to it, but a line per file keeps the corpus readable and diffable.
std::string OneLine(const std::string& text) {
  std::string out;
  bool space = false;
  for (const char c : text) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f') {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

fs::path Normal(const fs::path& path) {
  std::error_code error;
  const fs::path canonical = fs::weakly_canonical(fs::absolute(path), error);
  return (error ? fs::absolute(path) : canonical).lexically_normal();
}

bool IsInside(const fs::path& path, const fs::path& folder) {
  const fs::path relative = Normal(path).lexically_relative(Normal(folder));
  return !relative.empty() && *relative.begin() != "..";
}

// Checks that `out` may be written (see ExportForAligner) and returns the earlier export in it;
// `leftovers` receives the temporary files an interrupted atomic write of it left behind.
std::optional<AlignerManifest> CheckExportFolder(const fs::path& out, const fs::path& session_dir,
                                                 std::vector<fs::path>& leftovers) {
  if (Normal(out) == Normal(session_dir))
    throw Error("export for the aligner: " + out.string() + " is the session folder; choose a folder of its own, e.g. beside the session");
  for (const char* sub : {"takes", "audio", "labels", "truth"})
    if (IsInside(out, session_dir / sub))
      throw Error("export for the aligner: " + out.string() + " is inside the session's " + sub +
                  "/ folder; choose a folder of its own, e.g. beside the session");
  std::error_code error;
  if (!fs::exists(out, error)) return std::nullopt;
  if (!fs::is_directory(out, error)) throw Error("export for the aligner: " + out.string() + " is a file, not a folder; choose another --out");
  if (fs::is_empty(out, error)) return std::nullopt;
  const fs::path manifest_path = out / kAlignerManifestName;
  if (!fs::is_regular_file(manifest_path, error))
    throw Error("export for the aligner: " + out.string() + " is not empty and holds no " + kAlignerManifestName +
                ", so it is not an earlier aligner export; facecap never writes over files it did not write: "
                "choose an empty or new folder");
  AlignerManifest earlier;
  try {
    earlier = AlignerManifest::Load(manifest_path);
  } catch (const Error& e) {
    throw Error("export for the aligner: " + out.string() + " is not empty and its " + kAlignerManifestName +
                " cannot be read (" + e.what() + "); choose an empty or new folder");
  }
  if (Normal(earlier.session_dir) != Normal(session_dir))
    throw Error("export for the aligner: " + out.string() + " holds an aligner export of another session (" +
                earlier.session_dir.string() + "), not of " + session_dir.string() + "; choose another folder");
  // Only what the earlier export wrote (and its atomic writes' leftovers) may be there.
  std::set<std::string> ours = {kAlignerManifestName};
  for (const auto& take : earlier.takes) ours.insert({take.wav, take.lab});
  std::vector<std::string> foreign;
  for (auto it = fs::recursive_directory_iterator(out, error); it != fs::recursive_directory_iterator(); it.increment(error)) {
    if (error) break;
    const std::string relative = it->path().lexically_relative(out).generic_string();
    if (it->is_directory()) {
      if (relative != earlier.speaker) foreign.push_back(relative + "/");
      continue;
    }
    if (ours.count(relative)) continue;
    bool leftover = false;
    for (const auto& name : ours) leftover = leftover || relative.rfind(name + ".tmp-", 0) == 0;
    if (leftover) leftovers.push_back(it->path());
    else foreign.push_back(relative);
  }
  if (!foreign.empty()) {
    std::string list;
    for (std::size_t i = 0; i < foreign.size() && i < 5; ++i) list += (i ? ", " : "") + foreign[i];
    if (foreign.size() > 5) list += ", … (" + std::to_string(foreign.size()) + " in all)";
    throw Error("export for the aligner: " + out.string() + " is an earlier aligner export of this session but also holds " +
                "files it did not write (" + list + "); facecap never writes over them: move them away or choose another folder");
  }
  return earlier;
}

// A scratch folder for RunSync's all-channel cuts, outside the session and the export.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = (fs::temp_directory_path() / "facecap-aligner-XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw IoError("cannot create a scratch folder in " + fs::temp_directory_path().string());
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code error;
    fs::remove_all(path_, error);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

}  // namespace

const AlignerTake* AlignerManifest::FindTake(const std::string& id) const {
  for (const auto& take : takes)
    if (take.id == id) return &take;
  return nullptr;
}

const AlignerSkippedTake* AlignerManifest::FindSkipped(const std::string& id) const {
  for (const auto& take : skipped)
    if (take.id == id) return &take;
  return nullptr;
}

std::string AlignerManifest::ToJsonText() const {
  nlohmann::ordered_json json;
  json["format"] = kFormat;
  json["version"] = kVersion;
  json["complete"] = complete;
  json["session"] = session;
  json["session_dir"] = session_dir.string();
  json["speaker"] = speaker;
  json["speech_channel"] = speech_channel;
  json["phone_set"] = core::ToString(phone_set);
  json["time_base"] = "take";
  json["time_base_note"] =
      "time 0 of each wav and of its aligner TextGrid is the take's frame 0; file time f is take time "
      "(first_sample / audio_rate_hz + f - offset_s) / (1 + drift_ppm * 1e-6)";
  json["takes"] = nlohmann::ordered_json::array();
  for (const auto& take : takes)
    json["takes"].push_back({{"id", take.id},
                             {"wav", take.wav},
                             {"lab", take.lab},
                             {"text", take.text},
                             {"audio_file", take.audio_file},
                             {"audio_rate_hz", take.audio_rate_hz},
                             {"first_sample", take.first_sample},
                             {"samples", take.samples},
                             {"padded_samples", take.padded_samples},
                             {"wav_duration_s", take.wav_duration_s()},
                             {"offset_s", take.offset_s},
                             {"drift_ppm", take.drift_ppm},
                             {"frames", take.frames},
                             {"rate_hz", take.rate_hz},
                             {"duration_s", take.duration_s()}});
  json["skipped"] = nlohmann::ordered_json::array();
  for (const auto& take : skipped) json["skipped"].push_back({{"id", take.id}, {"reason", take.reason}});
  return json.dump(2) + "\n";
}

AlignerManifest AlignerManifest::FromJsonText(const std::string& text, const std::string& source_name) {
  const nlohmann::json json = io::ParseJson(text, source_name);
  const io::JsonFields root(json, source_name, "aligner manifest");
  const std::string format = root.RequiredString("format");
  if (format != kFormat) root.Fail("format", "\"" + std::string(kFormat) + "\"", root.Find("format"));
  if (const std::int64_t version = root.RequiredInteger("version"); version > kVersion)
    root.Fail("version", "a version this facecap reads (" + std::to_string(kVersion) + "; " + std::to_string(version) +
                             " is newer: update facecap or export again)", root.Find("version"));
  AlignerManifest manifest;
  manifest.complete = root.RequiredBool("complete");
  manifest.session = root.RequiredString("session");
  manifest.session_dir = root.RequiredString("session_dir");
  manifest.speaker = root.RequiredString("speaker");
  manifest.speech_channel = static_cast<int>(root.RequiredInteger("speech_channel"));
  const std::string phone_set = root.RequiredString("phone_set");
  const auto set = core::ParsePhoneSet(phone_set);
  if (!set) root.Fail("phone_set", "espeak-sv, sampa-sv, ipa or arpabet (\"" + phone_set + "\" is none of them)", root.Find("phone_set"));
  manifest.phone_set = *set;
  if (root.RequiredString("time_base") != "take") root.Fail("time_base", "\"take\"", root.Find("time_base"));
  const nlohmann::json& takes = root.RequiredArray("takes");
  for (std::size_t i = 0; i < takes.size(); ++i) {
    const io::JsonFields f = root.Element("takes", i, takes);
    AlignerTake take;
    take.id = f.RequiredString("id");
    take.wav = f.RequiredString("wav");
    take.lab = f.RequiredString("lab");
    take.text = f.RequiredString("text");
    take.audio_file = f.RequiredString("audio_file");
    take.audio_rate_hz = f.RequiredNumber("audio_rate_hz");
    take.first_sample = f.RequiredInteger("first_sample");
    take.samples = f.RequiredInteger("samples");
    take.padded_samples = f.RequiredInteger("padded_samples");
    take.offset_s = f.RequiredNumber("offset_s");
    take.drift_ppm = f.RequiredNumber("drift_ppm");
    take.frames = f.RequiredInteger("frames");
    take.rate_hz = f.RequiredNumber("rate_hz");
    if (!(take.audio_rate_hz > 0) || !(take.rate_hz > 0) || take.samples < 0 || take.frames < 0)
      f.Fail("", "audio_rate_hz and rate_hz > 0, samples and frames >= 0", &takes[i]);
    manifest.takes.push_back(std::move(take));
  }
  const nlohmann::json& skipped = root.RequiredArray("skipped", "an array (of the takes left out)");
  for (std::size_t i = 0; i < skipped.size(); ++i) {
    const io::JsonFields f = root.Element("skipped", i, skipped);
    manifest.skipped.push_back({f.RequiredString("id"), f.RequiredString("reason")});
  }
  return manifest;
}

AlignerManifest AlignerManifest::Load(const fs::path& path) {
  return FromJsonText(io::ReadFileBytes(path), path.string());
}

std::string SpeakerFolderName(const std::string& actor, const std::string& fallback) {
  std::string name = SafeName(actor);
  if (name.empty()) name = SafeName(fallback);
  return name.empty() ? "speaker" : name;
}

void AlignerExportOptions::Check() const {
  CheckOption(!out_dir.empty(), "aligner_export", "out_dir", "\"\"", "must name the export folder");
  CheckOption(threads >= 0, "aligner_export", "threads", threads, "must be >= 0");
  std::set<std::string> seen;
  for (const auto& id : take_ids) {
    CheckOption(!id.empty(), "aligner_export", "take_ids", "\"\"", "must not contain an empty take id");
    CheckOption(seen.insert(id).second, "aligner_export", "take_ids", id, "is named twice");
  }
}

AlignerExportSummary ExportForAligner(const fs::path& session_dir, const AlignerExportOptions& options,
                                      const JobControl& job) {
  options.Check();
  const auto started = std::chrono::steady_clock::now();
  SessionContext context;  // sync needs the folder and session.json only
  context.session_dir = session_dir;
  context.info = core::SessionInfo::Load(session_dir / "session.json");
  const std::vector<std::string> all_ids = SelectPrepTakes(session_dir, {});
  const std::vector<std::string> ids = options.take_ids.empty() ? all_ids : SelectPrepTakes(session_dir, options.take_ids);
  const std::set<std::string> selected(ids.begin(), ids.end());
  const fs::path& out = options.out_dir;
  std::vector<fs::path> leftovers;
  const std::optional<AlignerManifest> earlier = CheckExportFolder(out, session_dir, leftovers);

  AlignerManifest manifest;
  manifest.session = context.info.name;
  manifest.session_dir = Normal(session_dir);
  manifest.speaker =
      SpeakerFolderName(context.info.actor, context.info.name.empty() ? Normal(session_dir).filename().string() : context.info.name);
  manifest.speech_channel = context.info.speech_channel;
  manifest.phone_set = options.phone_set;

  // Every take with audio joins the clock fit, as in prep; only the selected ones with text are cut.
  ScratchDir scratch;
  std::vector<PrepTake> takes(all_ids.size());
  std::vector<std::string> reasons(all_ids.size());
  std::vector<PrepTake*> in_fit;
  for (std::size_t i = 0; i < all_ids.size(); ++i) {
    PrepTake& take = takes[i];
    take.id = all_ids[i];
    take.take_dir = scratch.path() / take.id;  // RunSync writes its cut here, never into the session
    try {
      take.info = core::TakeInfo::Load(core::TakeInfoPath(session_dir, take.id));
    } catch (const Error& e) {
      reasons[i] = std::string("cannot read take.json: ") + e.what();
      continue;
    }
    if (!take.info.audio_file)
      reasons[i] = "no audio_file in take.json (recorded without audio; import its recording first)";
    else if (!fs::is_regular_file(session_dir / *take.info.audio_file))
      reasons[i] = "its recording " + *take.info.audio_file + " is missing";
    else if (!take.info.capture_start_s)
      reasons[i] = "take.json has no capture_start_s, so the take cannot be placed in its recording";
    else if (take.info.frames <= 0)
      reasons[i] = "take.json has frames = 0";
    if (!reasons[i].empty()) continue;
    take.audio_file = *take.info.audio_file;
    in_fit.push_back(&take);
    if (OneLine(take.info.text).empty()) reasons[i] = "no prompt text (take.json \"text\" is empty), so no .lab transcript";
  }
  std::vector<std::size_t> planned;
  std::string why_none;
  for (std::size_t i = 0; i < all_ids.size(); ++i) {
    if (!selected.count(all_ids[i])) continue;
    if (reasons[i].empty()) planned.push_back(i);
    else if (why_none.size() < 600) why_none += (why_none.empty() ? "" : "; ") + all_ids[i] + ": " + reasons[i];
  }
  if (planned.empty())
    throw Error("export for the aligner: no take of " + session_dir.string() + " can be exported (" + why_none + ")");

  job.Report("sync fit", 0.02);
  try {
    FitSessionSync(context, in_fit, {});
  } catch (const Error& e) {
    throw Error(std::string("export for the aligner: the session's sync fit failed, so the takes cannot be cut from "
                            "their recordings: ") + e.what());
  }
  job.ThrowIfCancelled();

  // Files of the earlier export that this one does not write again go, so MFA sees this export only.
  AlignerExportSummary summary;
  std::set<std::string> writing;
  for (std::size_t i : planned)
    writing.insert({manifest.speaker + "/" + all_ids[i] + ".wav", manifest.speaker + "/" + all_ids[i] + ".lab"});
  if (earlier) {
    for (const auto& take : earlier->takes)
      for (const std::string& file : {take.wav, take.lab})
        if (std::error_code gone; !writing.count(file) && fs::remove(out / file, gone)) summary.removed.push_back(file);
    std::error_code error;
    for (const auto& file : leftovers) fs::remove(file, error);
    if (earlier->speaker != manifest.speaker) fs::remove(out / earlier->speaker, error);  // only if empty
  }
  fs::create_directories(out / manifest.speaker);
  // Written first, marked incomplete: an interrupted export is still recognised as this session's.
  for (std::size_t i : planned) {
    AlignerTake take;
    take.id = all_ids[i];
    take.wav = manifest.speaker + "/" + take.id + ".wav";
    take.lab = manifest.speaker + "/" + take.id + ".lab";
    take.audio_rate_hz = context.info.audio_rate_hz;
    take.rate_hz = takes[i].info.rate_hz;
    manifest.takes.push_back(take);
  }
  io::WriteFileAtomically(out / kAlignerManifestName, manifest.ToJsonText());

  std::vector<AlignerTake> written(planned.size());
  std::vector<std::string> failed(planned.size());
  std::atomic<std::size_t> done{0};
  const int threads = options.threads > 0 ? options.threads : core::HardwareThreads();
  core::ParallelFor(planned.size(), threads, [&](std::size_t k) {
    if (job.cancel.cancelled()) return;
    PrepTake& take = takes[planned[k]];
    SyncSummary cut;
    try {
      cut = RunSync(take, context, {});
    } catch (const Error& e) {
      failed[k] = e.what();
      return;
    }
    FACECAP_CHECK(IsInside(cut.output, scratch.path()));  // the session is never written
    // The speech channel of prep's own cut (RunSync wrote it to the scratch folder).
    core::AudioTrack audio;
    try {
      audio = io::ReadAudio(cut.output);
    } catch (const Error& e) {
      failed[k] = e.what();
      return;
    }
    const int channel = context.info.speech_channel;
    if (channel < 0 || channel >= audio.channel_count()) {
      failed[k] = take.audio_file + " has " + std::to_string(audio.channel_count()) +
                  " channel(s) but session.json speech_channel is " + std::to_string(channel) + " (0-based)";
      return;
    }
    core::AudioTrack mono(1, audio.frame_count(), audio.rate_hz);
    mono.samples.col(0) = audio.samples.col(channel);
    mono.channel_names = {"speech"};
    AlignerTake& entry = written[k];
    entry = manifest.takes[k];
    entry.text = OneLine(take.info.text);
    entry.audio_file = take.audio_file;
    entry.audio_rate_hz = audio.rate_hz;
    entry.first_sample = cut.first_sample;
    entry.samples = cut.samples;
    entry.padded_samples = cut.padded_samples;
    entry.offset_s = cut.offset_s;
    entry.drift_ppm = cut.drift_ppm;
    entry.frames = take.info.frames;
    entry.rate_hz = take.info.rate_hz;
    io::WriteAudio(mono, out / entry.wav, io::AudioEncoding::kPcm16, /*durable=*/false);
    io::WriteFileAtomically(out / entry.lab, entry.text + "\n", /*durable=*/false);
    std::error_code error;
    fs::remove_all(take.take_dir, error);
    job.Report("take " + std::to_string(++done) + "/" + std::to_string(planned.size()),
               0.05 + 0.9 * static_cast<double>(done) / static_cast<double>(planned.size()));
  });
  job.ThrowIfCancelled();

  manifest.takes.clear();
  std::size_t k = 0;
  for (std::size_t i = 0; i < all_ids.size(); ++i) {
    if (!selected.count(all_ids[i])) continue;
    if (k < planned.size() && planned[k] == i) {
      if (failed[k].empty()) manifest.takes.push_back(written[k]);
      else manifest.skipped.push_back({all_ids[i], failed[k]});
      ++k;
    } else {
      manifest.skipped.push_back({all_ids[i], reasons[i]});
    }
  }
  // The files of takes that failed after the planned manifest was written are not there.
  manifest.complete = true;
  io::WriteFileAtomically(out / kAlignerManifestName, manifest.ToJsonText());
  io::SyncFileSystem(out);
  for (const auto& skipped : manifest.skipped) Log().warn("export for the aligner: take {} skipped: {}", skipped.id, skipped.reason);

  summary.out_dir = out;
  summary.manifest = out / kAlignerManifestName;
  summary.speaker = manifest.speaker;
  summary.takes = manifest.takes;
  summary.skipped = manifest.skipped;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  job.Report("done", 1.0);
  return summary;
}

}  // namespace facecap::prep

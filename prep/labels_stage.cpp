#include "prep/labels_stage.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string_view>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "core/log.h"
#include "core/options.h"
#include "prep/aligner_export.h"

namespace facecap::prep {
namespace {

// A session-long recording has one aligner file for all its captures: parse it once, not once per
// take (that made prep quadratic in the number of takes). Keyed by path, size and modification
// time, so an edited file is read again.
std::shared_ptr<const core::Annotation> ReadAnnotationCached(const std::filesystem::path& path) {
  static std::mutex mutex;
  static std::map<std::string, std::pair<std::string, std::shared_ptr<const core::Annotation>>> cache;
  std::error_code error;
  const auto stamp = std::to_string(std::filesystem::file_size(path, error)) + ":" +
                     std::to_string(std::filesystem::last_write_time(path, error).time_since_epoch().count());
  {
    std::lock_guard lock(mutex);
    const auto it = cache.find(path.string());
    if (it != cache.end() && it->second.first == stamp) return it->second.second;
  }
  auto annotation = std::make_shared<const core::Annotation>(io::ReadAnnotation(path));
  std::lock_guard lock(mutex);
  if (cache.size() > 16) cache.clear();  // bounded: a session has a handful of audio files
  cache[path.string()] = {stamp, annotation};
  return annotation;
}


namespace fs = std::filesystem;

// Clipped slivers shorter than this are rounding residue of a neighbouring capture, not labels.
constexpr double kMinIntervalS = 1e-6;

// Labels aligners use for silence that a phone set's table may not list (the simulator's aligner
// writes "sil" between words even in espeak mnemonics; MFA writes "sp"/"spn").
constexpr std::array<std::string_view, 10> kSilenceTokens = {"sil", "sp", "spn", "_", "pau", "<p:>",
                                                             "<p>", "#",  "<sil>", "h#"};

[[noreturn]] void Fail(const PrepTake& take, const std::string& what) {
  throw Error("take " + take.id + ", labels: " + what);
}

std::string Join(const std::vector<std::string>& items, const char* separator = ", ") {
  std::string out;
  for (const auto& item : items) {
    if (!out.empty()) out += separator;
    out += item;
  }
  return out;
}

std::string TakeAudioFile(const PrepTake& take) {
  if (!take.audio_file.empty()) return take.audio_file;
  return take.info.audio_file.value_or("");
}

// Duration of the take: from the markers when loaded, else from take.json.
double TakeDuration(const PrepTake& take) {
  if (take.lab.frame_count() > 0 && take.lab.rate_hz > 0) return take.lab.duration_s();
  if (take.info.frames > 0 && take.info.rate_hz > 0) return take.info.duration_s();
  Fail(take, "the take has no frames (markers not loaded and take.json has frames = 0)");
}

// "phones" matches "phones" and "<speaker> - phones", ignoring ASCII case.
bool TierNameMatches(std::string_view tier, std::string_view wanted) {
  if (io::EqualsIgnoreCase(tier, wanted)) return true;
  const std::string suffix = " - " + std::string(wanted);
  return tier.size() > suffix.size() && io::EqualsIgnoreCase(tier.substr(tier.size() - suffix.size()), suffix);
}

const core::LabelTier* FindIntervalTier(const core::Annotation& annotation, const std::vector<std::string>& names) {
  for (const auto& name : names)
    for (const auto& tier : annotation.tiers)
      if (tier.kind == core::TierKind::kInterval && TierNameMatches(tier.name, name)) return &tier;
  return nullptr;
}

bool IsSilenceToken(std::string_view label) {
  return std::find(kSilenceTokens.begin(), kSilenceTokens.end(), label) != kSilenceTokens.end();
}

// Intervals of `tier` in take time, clipped to [0, duration], gaps filled with "" so the result
// covers the take exactly (training reads the tiers frame by frame and needs no holes). Gaps at
// the take's edges up to `edge_snap_s` are closed by stretching the first/last interval: a
// per-take file spans the take, up to the start's sample rounding and the drift, and would
// otherwise leave µs slivers of silence there.
core::LabelTier ToTakeTime(const core::LabelTier& tier, const std::string& name, double offset_s, double scale,
                           double duration, double edge_snap_s = kMinIntervalS) {
  core::LabelTier out{name, core::TierKind::kInterval, 0.0, duration, {}, {}};
  double cursor = 0.0;
  for (const auto& interval : tier.intervals) {
    double start = std::max(0.0, (interval.start_s - offset_s) / scale);
    const double end = std::min(duration, (interval.end_s - offset_s) / scale);
    if (end - start < kMinIntervalS) continue;
    if (out.intervals.empty() && start <= edge_snap_s) start = 0.0;
    if (start > cursor + kMinIntervalS) out.intervals.push_back({cursor, start, ""});
    // Rounding can leave a neighbour overlapping by a hair; the earlier boundary wins.
    out.intervals.push_back({std::max(start, cursor), end, interval.label});
    cursor = end;
  }
  if (duration > cursor + edge_snap_s) out.intervals.push_back({cursor, duration, ""});
  else if (!out.intervals.empty()) out.intervals.back().end_s = duration;
  return out;
}

std::vector<std::string> PhoneLabels(const core::LabelTier& phones) {
  std::vector<std::string> labels;
  for (const auto& interval : phones.intervals)
    if (!interval.label.empty() && !IsSilenceToken(interval.label)) labels.push_back(interval.label);
  return labels;
}

// MFA's Swedish phones are IPA with Chao tone letters for the word accents (a˥˧, ɛː˧˩) and
// aspiration on voiceless plosives (pʰ, t̪ʰ): neither changes what the face does, and the viseme
// map's IPA table (data/visemes/swedish25.json, not ours to extend here) lists the bare phones.
std::string StripMfaMarks(std::string_view phone) {
  std::string out;
  for (std::size_t i = 0; i < phone.size(); ++i) {
    const auto b0 = static_cast<unsigned char>(phone[i]);
    const auto b1 = i + 1 < phone.size() ? static_cast<unsigned char>(phone[i + 1]) : 0;
    if ((b0 == 0xCA && b1 == 0xB0) || (b0 == 0xCB && b1 >= 0xA5 && b1 <= 0xA9)) {  // U+02B0, U+02E5…U+02E9
      ++i;
      continue;
    }
    out += phone[i];
  }
  return out;
}

std::optional<int> LookupPhone(const core::VisemeMap& map, core::PhoneSet set, const std::string& phone) {
  if (auto found = map.Lookup(set, phone)) return found;
  if (set != core::PhoneSet::kIpa) return std::nullopt;
  const std::string bare = StripMfaMarks(phone);
  return bare.empty() || bare == phone ? std::nullopt : map.Lookup(set, bare);
}

std::vector<std::string> Unknown(const core::VisemeMap& map, core::PhoneSet set, const core::LabelTier& phones) {
  std::vector<std::string> unknown;
  for (const auto& phone : PhoneLabels(phones))
    if (!LookupPhone(map, set, phone) && std::find(unknown.begin(), unknown.end(), phone) == unknown.end())
      unknown.push_back(phone);
  return unknown;
}

fs::path LabelsDir(const LabelsOptions& options, const SessionContext& context) {
  return options.labels_dir.empty() ? context.session_dir / "labels" : options.labels_dir;
}

// Why no file was found, when the folder says more than "nothing there".
std::string NotFoundHint(const PrepTake& take, const fs::path& dir) {
  std::error_code ec;
  const fs::path manifest_path = dir / kAlignerManifestName;
  if (fs::is_regular_file(manifest_path, ec)) {
    const AlignerManifest manifest = AlignerManifest::Load(manifest_path);
    if (const AlignerSkippedTake* skipped = manifest.FindSkipped(take.id))
      return "; the take was not exported for the aligner (" + manifest_path.string() + ": " + skipped->reason + ")";
    if (!manifest.FindTake(take.id))
      return "; the take is not in the aligner export " + manifest_path.string() +
             " (recorded or selected after it?): export again and re-align";
    if (fs::is_regular_file(dir / manifest.speaker / (take.id + ".wav"), ec))
      return "; this is the export folder itself: run the aligner on it (mfa align " + dir.string() +
             " … OUT), copy " + kAlignerManifestName + " into OUT and pass OUT (docs/aligner.md)";
    return "; the aligner wrote no file for this take (MFA leaves out files it could not align: see its log), "
           "or OUT is not the output of this export";
  }
  for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
    for (const char* ext : {".TextGrid", ".json"})
      if (it->is_directory(ec) && fs::is_regular_file(it->path() / (take.id + ext), ec))
        return "; found " + (it->path().filename() / (take.id + ext)).string() +
               ", a per-take file laid out as the Montreal Forced Aligner writes an aligner export, but " +
               dir.string() + " holds no " + kAlignerManifestName +
               " to say it is in take time: copy it from the export folder (facecap export --format aligner) into " +
               dir.string() + " (docs/aligner.md)";
  return "";
}

// The manifest's record of `take`, checked against the take as it is now.
const AlignerTake& ExportedTake(const PrepTake& take, const SessionContext& context, const AlignerManifest& manifest,
                                const fs::path& manifest_path) {
  const std::string where = manifest_path.string();
  if (!manifest.complete)
    Fail(take, where + " is the manifest of an export that did not finish (\"complete\": false); export again and re-align");
  if (!manifest.session.empty() && !context.info.name.empty() && manifest.session != context.info.name)
    Fail(take, where + " is an aligner export of session \"" + manifest.session + "\" (" + manifest.session_dir.string() +
                   "), not of \"" + context.info.name + "\"; pass the aligner output of this session's export");
  const AlignerTake* exported = manifest.FindTake(take.id);
  if (!exported) {
    if (const AlignerSkippedTake* skipped = manifest.FindSkipped(take.id))
      Fail(take, "the take was not exported for the aligner (" + where + ": " + skipped->reason + ")");
    Fail(take, "the take is not in the aligner export " + where + " (recorded or selected after it?); export again and re-align");
  }
  if (exported->frames != take.info.frames || exported->rate_hz != take.info.rate_hz)
    Fail(take, "the take has " + std::to_string(take.info.frames) + " frames at " + io::FormatDouble(take.info.rate_hz) +
                   " Hz but was exported with " + std::to_string(exported->frames) + " at " +
                   io::FormatDouble(exported->rate_hz) + " Hz (" + where +
                   "); it changed since (trimmed?), so the aligner's times no longer fit it: export again and re-align");
  return *exported;
}

}  // namespace

void LabelsOptions::Check() const {
  CheckOption(!phone_tier_names.empty(), "labels", "phone_tier_names", "[]", "must name at least one tier");
  for (const auto& name : phone_tier_names)
    CheckOption(!name.empty(), "labels", "phone_tier_names", "\"\"", "must not contain an empty name");
  CheckOption(!fallback_class || !fallback_class->empty(), "labels", "fallback_class", "\"\"",
              "must name a viseme class when set");
  CheckOption(min_coverage >= 0.0 && min_coverage <= 1.0, "labels", "min_coverage", min_coverage,
              "must be in [0, 1]");
  CheckOption(max_duration_mismatch_s >= 0.0, "labels", "max_duration_mismatch_s", max_duration_mismatch_s,
              "must be >= 0");
}

const char* ToString(LabelTimeBase base) { return base == LabelTimeBase::kTake ? "take" : "audio"; }

std::optional<LabelFile> FindLabelFile(const PrepTake& take, const SessionContext& context, const LabelsOptions& options,
                                       std::vector<std::string>* looked_for) {
  const fs::path dir = LabelsDir(options, context);
  std::error_code ec;
  // The manifest beside the files is what makes them take time: MFA's own output says nothing of it.
  const fs::path manifest_path = dir / kAlignerManifestName;
  if (fs::is_regular_file(manifest_path, ec)) {
    const AlignerManifest manifest = AlignerManifest::Load(manifest_path);
    for (const char* ext : {".TextGrid", ".json"}) {
      const fs::path relative = fs::path(manifest.speaker) / (take.id + ext);
      if (looked_for) looked_for->push_back(relative.generic_string());
      if (fs::is_regular_file(dir / relative, ec)) return LabelFile{dir / relative, LabelTimeBase::kTake, manifest_path};
    }
    return std::nullopt;
  }
  // A speaker folder of such output holds <take-id>.TextGrid files, which the per-recording rule
  // below would read as audio time: refuse instead of misreading them.
  fs::path normal = dir.lexically_normal();
  if (normal.filename().empty()) normal = normal.parent_path();
  if (normal.has_parent_path() && fs::is_regular_file(normal.parent_path() / kAlignerManifestName, ec))
    throw Error("the labels folder " + dir.string() + " is a speaker folder of an aligner output (" +
                (normal.parent_path() / kAlignerManifestName).string() + " lies in its parent); pass the parent " +
                normal.parent_path().string() + " as the labels folder");

  std::vector<std::string> stems;
  const std::string audio = TakeAudioFile(take);
  if (!audio.empty()) stems.push_back(fs::path(audio).stem().string());
  if (std::find(stems.begin(), stems.end(), take.id) == stems.end()) stems.push_back(take.id);
  for (const auto& stem : stems)
    for (const char* ext : {".TextGrid", ".json", ".lab", ".par"}) {
      const fs::path candidate = dir / (stem + ext);
      if (looked_for) looked_for->push_back(candidate.filename().string());
      if (fs::is_regular_file(candidate, ec)) return LabelFile{candidate, LabelTimeBase::kAudio, {}};
    }
  return std::nullopt;
}

LabelsSummary RunLabels(PrepTake& take, const SessionContext& context, const LabelsOptions& options) {
  options.Check();
  if (!context.visemes) Fail(take, "the session has no viseme map (data/visemes/swedish25.json not loaded)");
  const core::VisemeMap& map = *context.visemes;
  std::optional<int> fallback;
  if (options.fallback_class) {
    fallback = map.FindClass(*options.fallback_class);
    if (!fallback) {
      std::vector<std::string> names;
      for (int c = 0; c < map.class_count(); ++c) names.push_back(map.class_name(c));
      Fail(take, "fallback_class \"" + *options.fallback_class + "\" is not a viseme class (" + Join(names) + ")");
    }
  }

  LabelsSummary summary;
  const double duration = TakeDuration(take);
  const fs::path dir = LabelsDir(options, context);
  std::vector<std::string> looked_for;
  std::optional<LabelFile> found;
  try {
    found = FindLabelFile(take, context, options, &looked_for);
  } catch (const FormatError&) {
    throw;
  } catch (const IoError&) {
    throw;
  } catch (const Error& error) {
    Fail(take, error.what());
  }
  const bool take_time = found && found->time_base == LabelTimeBase::kTake;
  const fs::path truth_file = context.session_dir / "truth" / take.id / "phones.TextGrid";
  // The truth transcription stands in when there is no aligner output, or when there is audio-time
  // output but the sync stage has not placed the take in audio time yet.
  const bool use_truth = options.use_truth_transcription && (!found || (!take_time && !take.audio_offset_s));
  double offset_s = 0.0, scale = 1.0;
  std::optional<AlignerManifest> manifest;
  const AlignerTake* exported = nullptr;
  if (use_truth) {
    if (!fs::is_regular_file(truth_file))
      Fail(take, "no aligner output in " + dir.string() + " (looked for " + Join(looked_for) +
                     ") and no truth transcription " + truth_file.string());
    summary.source = truth_file;
    summary.from_truth = true;
    summary.time_base = LabelTimeBase::kTake;
  } else if (!found) {
    const std::string audio = TakeAudioFile(take);
    Fail(take, "no aligner output for " + (audio.empty() ? std::string("the take's audio") : audio) + " in " +
                   dir.string() + " (looked for " + Join(looked_for) + ")" +
                   [&] {
                     const std::string hint = NotFoundHint(take, dir);
                     return hint.empty() ? std::string("; run the forced aligner on the audio, or set "
                                                       "use_truth_transcription for a simulated session")
                                         : hint;
                   }());
  } else if (take_time) {
    manifest = AlignerManifest::Load(found->manifest);
    exported = &ExportedTake(take, context, *manifest, found->manifest);
    summary.source = found->file;
    summary.time_base = LabelTimeBase::kTake;
    summary.manifest = found->manifest;
    // File time f is audio time first_sample/rate + f of the recording. Through the take's current
    // sync when it has one for that recording (the same fit as at export, unless the session
    // changed), else through the fit the manifest recorded.
    const double file_start_s = static_cast<double>(exported->first_sample) / exported->audio_rate_hz;
    if (take.audio_offset_s && TakeAudioFile(take) == exported->audio_file) {
      offset_s = *take.audio_offset_s - file_start_s;
      scale = 1.0 + take.drift_ppm * 1e-6;
      if (std::abs(*take.audio_offset_s - exported->offset_s) > 1e-3)
        summary.warnings.push_back("the sync fit moved the take by " +
                                   io::FormatDouble(1e3 * (*take.audio_offset_s - exported->offset_s)) +
                                   " ms since the export; the labels follow the recording");
    } else {
      offset_s = exported->offset_s - file_start_s;
      scale = 1.0 + exported->drift_ppm * 1e-6;
    }
  } else {
    if (!take.audio_offset_s)
      Fail(take, "the sync stage has not run (no audio offset), so " + found->file.filename().string() +
                     " (audio time) cannot be placed in take time; run sync first");
    summary.source = found->file;
    offset_s = *take.audio_offset_s;
    scale = 1.0 + take.drift_ppm * 1e-6;
  }

  const std::shared_ptr<const core::Annotation> source_ptr = ReadAnnotationCached(summary.source);
  const core::Annotation& source = *source_ptr;
  if (exported && std::abs(source.end_s - exported->wav_duration_s()) > options.max_duration_mismatch_s)
    Fail(take, summary.source.string() + ": xmax " + io::FormatDouble(source.end_s) +
                   " s does not match the take's duration " + io::FormatDouble(duration) + " s (its exported wav " +
                   exported->wav + " lasts " + io::FormatDouble(exported->wav_duration_s()) + " s; tolerance " +
                   io::FormatDouble(options.max_duration_mismatch_s) +
                   " s): the file is not the aligner's output for this take as exported; export again and re-align");
  const core::LabelTier* phone_tier = FindIntervalTier(source, options.phone_tier_names);
  if (!phone_tier) {
    std::vector<std::string> present;
    for (const auto& tier : source.tiers) present.push_back("\"" + tier.name + "\" (" + core::ToString(tier.kind) + ")");
    Fail(take, summary.source.filename().string() + " has no interval tier named " +
                   Join(options.phone_tier_names, " or ") + " (tiers present: " +
                   (present.empty() ? std::string("none") : Join(present)) + ")");
  }
  summary.phone_tier = phone_tier->name;
  const core::LabelTier* word_tier = FindIntervalTier(source, {options.word_tier});

  // A per-take file covers [0, xmax], xmax within max_duration_mismatch_s of the take (checked above).
  const double edge_snap_s = exported ? options.max_duration_mismatch_s : kMinIntervalS;
  core::LabelTier phones = ToTakeTime(*phone_tier, "phones", offset_s, scale, duration, edge_snap_s);
  core::LabelTier words = word_tier ? ToTakeTime(*word_tier, "words", offset_s, scale, duration, edge_snap_s)
                                    : core::LabelTier{"words", core::TierKind::kInterval, 0.0, duration,
                                                      {{0.0, duration, ""}}, {}};

  // Coverage: the span of labelled intervals inside the take. A wrong offset or another take's
  // file leaves nothing, or only a sliver, inside.
  double first = duration, last = 0.0;
  for (const auto& interval : phones.intervals)
    if (!interval.label.empty()) {
      first = std::min(first, interval.start_s);
      last = std::max(last, interval.end_s);
    }
  summary.coverage = duration > 0 && last > first ? (last - first) / duration : 0.0;
  if (summary.coverage <= 0.0)
    Fail(take, summary.source.filename().string() + " has no labels inside the take (0 … " +
                   io::FormatDouble(duration) + " s take time" +
                   (summary.from_truth ? std::string(")") : ", audio offset " + io::FormatDouble(offset_s) +
                                                                 " s); check the sync result"));
  if (summary.coverage < options.min_coverage)
    Fail(take, summary.source.filename().string() + " labels cover only " +
                   std::to_string(static_cast<int>(std::lround(100 * summary.coverage))) + " % of the take (min_coverage " +
                   std::to_string(static_cast<int>(std::lround(100 * options.min_coverage))) +
                   " %); the labels do not belong to this take or the sync offset is wrong");
  for (const auto& word : words.intervals)
    if (!word.label.empty()) ++summary.words;

  // Phone set: the configured one, or with detection the first set that maps every phone.
  // An aligner export names the phone set of the dictionary it was made for.
  const core::PhoneSet configured = manifest ? manifest->phone_set : options.phone_set;
  summary.phone_set = configured;
  std::vector<std::string> unknown = Unknown(map, configured, phones);
  if (!unknown.empty() && options.detect_phone_set)
    for (core::PhoneSet set : core::kAllPhoneSets)
      if (set != configured && Unknown(map, set, phones).empty()) {
        summary.phone_set = set;
        unknown.clear();
        summary.warnings.push_back(std::string("phones are not ") + core::ToString(configured) + "; detected " +
                                   core::ToString(set));
        break;
      }
  if (!unknown.empty()) {
    if (!fallback)
      Fail(take, std::to_string(unknown.size()) + " phone(s) of " + summary.source.filename().string() +
                     " are not in phone set " + core::ToString(summary.phone_set) + ": " + Join(unknown) +
                     (manifest ? std::string("; the export named this phone set (") + found->manifest.filename().string() +
                                     " \"phone_set\"): export again with the aligner dictionary's phone set, add the "
                                     "phones to the viseme map, or set fallback_class"
                               : std::string("; choose the aligner's phone set, add them to the viseme map, or set "
                                             "fallback_class")));
    summary.fallback_phones = unknown;
    summary.warnings.push_back("unknown phones mapped to " + *options.fallback_class + ": " + Join(unknown));
  }

  core::LabelTier visemes{"visemes", core::TierKind::kInterval, 0.0, duration, {}, {}};
  for (const auto& interval : phones.intervals) {
    int cls = map.silence_class();
    if (!interval.label.empty()) {
      if (auto known = LookupPhone(map, summary.phone_set, interval.label)) cls = *known;
      else if (!IsSilenceToken(interval.label)) cls = *fallback;  // unknown implies fallback here
    }
    if (cls != map.silence_class()) ++summary.phones;
    visemes.intervals.push_back({interval.start_s, interval.end_s, map.class_name(cls)});
  }
  // MFA aligns a word missing from its dictionary as one "spn" (spoken noise) phone: silence to the
  // viseme map, though the actor spoke. Say which words, so they can be added and aligned again.
  std::vector<std::string> unaligned_words;
  for (const auto& interval : phones.intervals) {
    if (interval.label != "spn") continue;
    const double middle = 0.5 * (interval.start_s + interval.end_s);
    std::string word = "?";
    for (const auto& w : words.intervals)
      if (w.start_s <= middle && middle < w.end_s && !w.label.empty()) word = w.label;
    unaligned_words.push_back(word);
  }
  if (!unaligned_words.empty())
    summary.warnings.push_back(std::to_string(unaligned_words.size()) + " word(s) aligned as \"spn\" (not in the "
                               "aligner's dictionary: " + Join(unaligned_words) +
                               "): their visemes are silence; add them to the dictionary and align again");
  for (const auto& warning : summary.warnings) Log().warn("take {}, labels: {}", take.id, warning);

  take.labels = core::Annotation{0.0, duration, {std::move(words), std::move(phones), std::move(visemes)}};
  nlohmann::json details{{"source", summary.source.lexically_relative(context.session_dir).string()},
                         {"from_truth", summary.from_truth},
                         {"time_base", ToString(summary.time_base)},
                         {"phone_tier", summary.phone_tier},
                         {"phone_set", core::ToString(summary.phone_set)},
                         {"words", summary.words},
                         {"phones", summary.phones},
                         {"coverage", summary.coverage}};
  if (exported) {
    details["manifest"] = summary.manifest.string();
    details["audio_file"] = exported->audio_file;
    details["first_sample"] = exported->first_sample;
    // Take time = (file time − file_offset_s) / (1 + drift_ppm·10⁻⁶).
    details["file_offset_s"] = offset_s;
    details["drift_ppm"] = 1e6 * (scale - 1.0);
  } else if (!summary.from_truth) {
    details["audio_offset_s"] = offset_s;
    details["drift_ppm"] = take.drift_ppm;
  }
  if (!summary.warnings.empty()) details["warnings"] = summary.warnings;
  if (!summary.fallback_phones.empty()) details["fallback_phones"] = summary.fallback_phones;
  take.AddHistory(core::Stage::kLabels, std::move(details));
  return summary;
}

}  // namespace facecap::prep

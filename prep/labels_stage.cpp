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
// covers the take exactly (training reads the tiers frame by frame and needs no holes).
core::LabelTier ToTakeTime(const core::LabelTier& tier, const std::string& name, double offset_s, double scale,
                           double duration) {
  core::LabelTier out{name, core::TierKind::kInterval, 0.0, duration, {}, {}};
  double cursor = 0.0;
  for (const auto& interval : tier.intervals) {
    const double start = std::max(0.0, (interval.start_s - offset_s) / scale);
    const double end = std::min(duration, (interval.end_s - offset_s) / scale);
    if (end - start < kMinIntervalS) continue;
    if (start > cursor + kMinIntervalS) out.intervals.push_back({cursor, start, ""});
    // Rounding can leave a neighbour overlapping by a hair; the earlier boundary wins.
    out.intervals.push_back({std::max(start, cursor), end, interval.label});
    cursor = end;
  }
  if (duration > cursor + kMinIntervalS) out.intervals.push_back({cursor, duration, ""});
  else if (!out.intervals.empty()) out.intervals.back().end_s = duration;
  return out;
}

std::vector<std::string> PhoneLabels(const core::LabelTier& phones) {
  std::vector<std::string> labels;
  for (const auto& interval : phones.intervals)
    if (!interval.label.empty() && !IsSilenceToken(interval.label)) labels.push_back(interval.label);
  return labels;
}

std::vector<std::string> Unknown(const core::VisemeMap& map, core::PhoneSet set, const core::LabelTier& phones) {
  return map.UnknownPhones(set, PhoneLabels(phones));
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
}

std::optional<fs::path> FindAlignerOutput(const PrepTake& take, const SessionContext& context,
                                          const LabelsOptions& options, std::vector<std::string>* looked_for) {
  const fs::path dir = options.labels_dir.empty() ? context.session_dir / "labels" : options.labels_dir;
  std::vector<std::string> stems;
  const std::string audio = TakeAudioFile(take);
  if (!audio.empty()) stems.push_back(fs::path(audio).stem().string());
  if (std::find(stems.begin(), stems.end(), take.id) == stems.end()) stems.push_back(take.id);
  for (const auto& stem : stems)
    for (const char* ext : {".TextGrid", ".json", ".lab", ".par"}) {
      const fs::path candidate = dir / (stem + ext);
      if (looked_for) looked_for->push_back(candidate.filename().string());
      std::error_code ec;
      if (fs::is_regular_file(candidate, ec)) return candidate;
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
  std::vector<std::string> looked_for;
  const auto aligner = FindAlignerOutput(take, context, options, &looked_for);
  const fs::path truth_file = context.session_dir / "truth" / take.id / "phones.TextGrid";
  // The truth transcription stands in when there is no aligner output, or when there is but the
  // sync stage has not placed the take in audio time yet.
  const bool use_truth = options.use_truth_transcription && (!aligner || !take.audio_offset_s);
  double offset_s = 0.0, scale = 1.0;
  if (use_truth) {
    if (!fs::is_regular_file(truth_file))
      Fail(take, "no aligner output in " + (options.labels_dir.empty() ? fs::path("labels") : options.labels_dir).string() +
                     " (looked for " + Join(looked_for) + ") and no truth transcription " + truth_file.string());
    summary.source = truth_file;
    summary.from_truth = true;
  } else {
    const std::string audio = TakeAudioFile(take);
    if (!aligner) {
      const std::string dir = options.labels_dir.empty() ? "labels/" : options.labels_dir.string() + "/";
      Fail(take, "no aligner output for " + (audio.empty() ? std::string("the take's audio") : audio) + " in " + dir +
                     " (looked for " + Join(looked_for) +
                     "); run the forced aligner on the audio, or set use_truth_transcription for a simulated session");
    }
    if (!take.audio_offset_s)
      Fail(take, "the sync stage has not run (no audio offset), so " + aligner->filename().string() +
                     " (audio time) cannot be placed in take time; run sync first");
    summary.source = *aligner;
    offset_s = *take.audio_offset_s;
    scale = 1.0 + take.drift_ppm * 1e-6;
  }

  const std::shared_ptr<const core::Annotation> source_ptr = ReadAnnotationCached(summary.source);
  const core::Annotation& source = *source_ptr;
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

  core::LabelTier phones = ToTakeTime(*phone_tier, "phones", offset_s, scale, duration);
  core::LabelTier words = word_tier ? ToTakeTime(*word_tier, "words", offset_s, scale, duration)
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
  summary.phone_set = options.phone_set;
  std::vector<std::string> unknown = Unknown(map, options.phone_set, phones);
  if (!unknown.empty() && options.detect_phone_set)
    for (core::PhoneSet set : core::kAllPhoneSets)
      if (set != options.phone_set && Unknown(map, set, phones).empty()) {
        summary.phone_set = set;
        unknown.clear();
        summary.warnings.push_back(std::string("phones are not ") + core::ToString(options.phone_set) + "; detected " +
                                   core::ToString(set));
        break;
      }
  if (!unknown.empty()) {
    if (!fallback)
      Fail(take, std::to_string(unknown.size()) + " phone(s) of " + summary.source.filename().string() +
                     " are not in phone set " + core::ToString(summary.phone_set) + ": " + Join(unknown) +
                     "; choose the aligner's phone set, add them to the viseme map, or set fallback_class");
    summary.fallback_phones = unknown;
    summary.warnings.push_back("unknown phones mapped to " + *options.fallback_class + ": " + Join(unknown));
  }

  core::LabelTier visemes{"visemes", core::TierKind::kInterval, 0.0, duration, {}, {}};
  for (const auto& interval : phones.intervals) {
    int cls = map.silence_class();
    if (!interval.label.empty()) {
      if (auto found = map.Lookup(summary.phone_set, interval.label)) cls = *found;
      else if (!IsSilenceToken(interval.label)) cls = *fallback;  // unknown implies fallback here
    }
    if (cls != map.silence_class()) ++summary.phones;
    visemes.intervals.push_back({interval.start_s, interval.end_s, map.class_name(cls)});
  }
  for (const auto& warning : summary.warnings) Log().warn("take {}, labels: {}", take.id, warning);

  take.labels = core::Annotation{0.0, duration, {std::move(words), std::move(phones), std::move(visemes)}};
  nlohmann::json details{{"source", summary.source.lexically_relative(context.session_dir).string()},
                         {"from_truth", summary.from_truth},
                         {"phone_tier", summary.phone_tier},
                         {"phone_set", core::ToString(summary.phone_set)},
                         {"words", summary.words},
                         {"phones", summary.phones},
                         {"coverage", summary.coverage}};
  if (!summary.from_truth) {
    details["audio_offset_s"] = offset_s;
    details["drift_ppm"] = take.drift_ppm;
  }
  if (!summary.fallback_phones.empty()) details["fallback_phones"] = summary.fallback_phones;
  take.AddHistory(core::Stage::kLabels, std::move(details));
  return summary;
}

}  // namespace facecap::prep

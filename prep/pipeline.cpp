// RunPrep: every stage over every take of a session (or the selected ones), with a per-take
// report, take.json history and the corpus export.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/log.h"
#include "core/parallel.h"
#include "prep/head_frame_session_gains.h"
#include "prep/corpus_export.h"
#include "prep/fap_stage.h"
#include "prep/filter.h"
#include "prep/gap_fill.h"
#include "prep/head_frame.h"
#include "prep/identify.h"
#include "prep/labels_stage.h"
#include "prep/marker_artefacts.h"
#include "prep/pipeline.h"
#include "prep/pipeline_options.h"
#include "prep/sync_stage.h"

namespace facecap::prep {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// PrepReport::timing: seconds per stage summed over the takes, added to from the worker threads.
class StageTimes {
 public:
  void Add(const std::string& stage, double seconds) {
    std::lock_guard<std::mutex> lock(mutex_);
    seconds_[stage] += seconds;
  }
  // Runs body() and adds its time to `stage`, also when it throws.
  template <typename Body>
  void Time(const std::string& stage, Body&& body) {
    struct Stop {
      StageTimes& times;
      const std::string& stage;
      Clock::time_point start = Clock::now();
      ~Stop() { times.Add(stage, SecondsSince(start)); }
    } stop{*this, stage};
    body();
  }
  void AddTo(std::map<std::string, double>& timing) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [stage, seconds] : seconds_) timing["stage " + stage] += seconds;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, double> seconds_;
};

// Take ids in capture order (take.json capture_start_s, then id). A take.json that cannot be read
// is listed last: loading it then fails that take alone, with the file and field in its report.
std::vector<std::string> SessionTakeIds(const std::filesystem::path& session_dir) {
  std::vector<std::pair<double, std::string>> takes;
  if (!std::filesystem::is_directory(session_dir / "takes"))
    throw IoError(session_dir.string() + " is not a session folder (no takes/ inside)");
  for (const auto& entry : std::filesystem::directory_iterator(session_dir / "takes")) {
    if (!std::filesystem::exists(entry.path() / "take.json")) continue;
    double start = std::numeric_limits<double>::infinity();
    try {
      start = core::TakeInfo::Load(entry.path() / "take.json").capture_start_s.value_or(0.0);
    } catch (const Error&) {
    }
    takes.emplace_back(start, entry.path().filename().string());
  }
  std::sort(takes.begin(), takes.end());
  std::vector<std::string> ids;
  for (auto& [start, id] : takes) ids.push_back(std::move(id));
  return ids;
}

// The session's fits (sync, slide gains) when only some takes are prepared: the others take part
// through their take.json alone (read only: nothing of theirs is written). A take.json that
// cannot be read is left out, as a take that fails to load is in a whole-session run.
std::vector<PrepTake> LoadPeers(const std::filesystem::path& session_dir, const std::vector<std::string>& all_ids,
                                const std::set<std::string>& selected) {
  std::vector<PrepTake> peers;
  for (const auto& id : all_ids) {
    if (selected.count(id)) continue;
    PrepTake peer;
    peer.id = id;
    peer.take_dir = session_dir / "takes" / id;
    try {
      peer.info = core::TakeInfo::Load(peer.take_dir / "take.json");
    } catch (const Error& error) {
      Log().warn("prep: take {} left out of the session's fits (sync, slide gains): {}", id, error.what());
      continue;
    }
    if (peer.info.audio_file) peer.audio_file = *peer.info.audio_file;
    peers.push_back(std::move(peer));
  }
  return peers;
}

void MarkFailed(TakeReport& report, Stage stage, const std::string& error) {
  if (!report.ok) return;
  report.ok = false;
  report.failed_stage = ToString(stage);
  report.error = error;
  Log().warn("prep: take {}: {}: {}", report.id, ToString(stage), error);
}

// Runs one stage of a take, timing it; a failure marks the take and skips the rest.
struct StageRunner {
  TakeReport& report;
  const PrepOptions& options;
  StageTimes& times;
  template <typename Body>
  void operator()(Stage stage, Body&& body) {
    if (!report.ok || !options.stages.count(stage)) return;
    try {
      times.Time(ToString(stage), body);
    } catch (const Error& error) {
      MarkFailed(report, stage, error.what());
    }
  }
};

void ReportHeadFrame(const HeadFrameSummary& s, TakeReport& report) {
  report.head_residual_mm = s.median_residual_mm;
  report.stages["head"] = {{"invalid_frames", s.invalid_frames}, {"median_residual_mm", s.median_residual_mm},
                           {"p95_residual_mm", s.p95_residual_mm}, {"max_rotation_deg", s.max_rotation_deg},
                           {"slide_model_frames", s.slide_model_frames},
                           {"session_slide_gains", s.slide_model_session_gains}};
}

// The per-take stages up to the head frame (independent per take, so they run in parallel).
// `slide_record`: what the take's slide model learned of its own (SlideGainRecord), for the
// session's gains.
void RunMarkerStages(PrepTake& take, TakeReport& report, const SessionContext& context, const PrepOptions& options,
                     StageTimes& times, nlohmann::json& slide_record) {
  StageRunner run{report, options, times};
  run(Stage::kIdentify, [&] {
    const IdentifySummary s = RunIdentify(take, context, options.identify);
    report.stages["identify"] = {{"ghosts_rejected", s.ghosts_rejected}, {"labelled_samples", s.labelled_samples},
                                 {"swaps_repaired", s.swaps_repaired}};
  });
  // Marker artefacts (jumps, label swaps, spikes) are repaired first, as part of the head stage:
  // the head frame fits the references of every frame, and a jump or a spike there would move it.
  if (options.marker_artefacts.enabled)
    run(Stage::kHeadFrame, [&] {
      const MarkerArtefactSummary s = RunMarkerArtefacts(take, context, options.marker_artefacts);
      report.stages["artefacts"] = {{"jumps", s.jumps}, {"jump_frames", s.jump_frames}, {"swaps", s.swaps},
                                    {"swap_frames", s.swap_frames}, {"spikes", s.spikes},
                                    {"spike_samples", s.spike_samples}, {"changed_samples", s.changed_samples}};
    });
  if (context.face_layout)
    run(Stage::kHeadFrame, [&] {
      const HeadFrameSummary s = RunHeadFrame(take, context, options.head_frame);
      slide_record = SlideGainRecord(s);
      ReportHeadFrame(s, report);
    });
  else if (options.stages.count(Stage::kHeadFrame))
    report.stages["head"] = {{"skipped", "the marker layout '" + context.layout.name +
                                             "' is not a face layout (no 3 reference markers with MPEG-4 facial markers)"}};
}

// The session's slide gains (prep/head_frame_session_gains.h) from the takes' own fits and, for
// a subset, the other takes' recorded ones. Empty when no take fitted any.
HeadFrameSessionModel PoolSlideGains(const std::vector<nlohmann::json>& records, const std::vector<PrepTake>& peers,
                                     PrepReport& report) {
  HeadFrameModelBuilder builder;
  int takes = 0, peer_takes = 0;
  for (const auto& record : records)
    if (!record.is_null() && !record.empty() && AddSlideGainRecord(builder, record)) ++takes;
  for (const auto& peer : peers) {
    const nlohmann::json record = LastSlideGainRecord(peer.info);
    if (record.is_null()) continue;
    std::string why;
    if (AddSlideGainRecord(builder, record, &why)) {
      ++peer_takes;
    } else {
      Log().warn("prep: take {}: its take.json slide-model record is left out of the session gains: {}", peer.id, why);
    }
  }
  HeadFrameSessionModel model = builder.Build();
  nlohmann::json gains = nlohmann::json::object();
  for (const auto& [name, g] : model.slide_gains)
    gains[name] = {{g(0, 0), g(0, 1), g(0, 2)}, {g(1, 0), g(1, 1), g(1, 2)}, {g(2, 0), g(2, 1), g(2, 2)}};
  report.session_slide_gains = {{"takes", takes}, {"recorded_takes", peer_takes}, {"gains", std::move(gains)}};
  return model;
}

// The per-take stages after the head frame's first pass: the head frame again with the session's
// slide gains (takes whose own slide model ran), then gaps and filter.
void RunCleanStages(PrepTake& take, TakeReport& report, const SessionContext& context, const PrepOptions& options,
                    StageTimes& times, const HeadFrameSessionModel* session_gains, const nlohmann::json& slide_record) {
  StageRunner run{report, options, times};
  if (session_gains && context.face_layout && !slide_record.is_null() && !slide_record.empty())
    run(Stage::kHeadFrame, [&] {
      // The first pass's entry is replaced, not repeated: the take's history says what was kept.
      for (auto entry = take.info.history.rbegin(); entry != take.info.history.rend(); ++entry)
        if (IsHeadFrameFitEntry(*entry)) {
          take.info.history.erase(std::next(entry).base());
          break;
        }
      const HeadFrameSummary s = RunHeadFrame(take, context, options.head_frame, session_gains);
      take.info.history.back().details[kSlideModelTakeFitKey] = slide_record;  // the take's own fit, for later subsets
      ReportHeadFrame(s, report);
    });
  run(Stage::kGaps, [&] {
    const GapFillSummary s = RunGapFill(take, context, options.gap_fill);
    report.stages["gaps"] = {{"gaps", s.gaps}, {"filled_samples", s.filled_samples},
                             {"by_pchip", s.filled_by_pchip}, {"by_correlation", s.filled_by_correlation},
                             {"by_pca", s.filled_by_pca}, {"by_rigid", s.filled_by_rigid},
                             {"by_pattern", s.filled_by_pattern}, {"left_missing", s.left_missing}};
  });
  run(Stage::kFilter, [&] {
    FilterOptions filter = options.filter;
    filter.cutoff_hz = std::min(filter.cutoff_hz, 0.4 * take.lab.rate_hz);  // stays below Nyquist at any rate
    const FilterSummary s = RunFilter(take, context, filter);
    report.stages["filter"] = {{"runs_filtered", s.runs_filtered}, {"rms_change_mm", s.rms_change_mm}};
  });
}

void FillSampleFractions(const PrepTake& take, TakeReport& report) {
  const core::Take& markers = take.head ? *take.head : take.lab;
  report.frames = markers.frame_count();
  const double total = static_cast<double>(markers.frame_count()) * markers.marker_count();
  if (total <= 0) return;
  std::int64_t filled = 0, invalid = 0, missing = 0;
  for (std::int64_t f = 0; f < markers.frame_count(); ++f)
    for (int m = 0; m < markers.marker_count(); ++m) {
      filled += (markers.flags(f, m) & core::kFilled) ? 1 : 0;
      invalid += (markers.flags(f, m) & core::kInvalid) ? 1 : 0;
      missing += markers.IsPresent(f, m) ? 0 : 1;
    }
  report.filled_fraction = static_cast<double>(filled) / total;
  report.invalid_fraction = static_cast<double>(invalid) / total;
  report.missing_fraction = static_cast<double>(missing) / total;
}

}  // namespace

std::vector<std::string> SelectPrepTakes(const std::filesystem::path& session_dir,
                                         const std::vector<std::string>& take_ids) {
  std::vector<std::string> ids = SessionTakeIds(session_dir);
  if (take_ids.empty()) return ids;
  const std::set<std::string> known(ids.begin(), ids.end());
  std::vector<std::string> unknown;
  for (const auto& id : take_ids)
    if (!known.count(id)) unknown.push_back(id);
  if (!unknown.empty()) {
    std::string message = "prep: session " + session_dir.string() + " has no take";
    message += unknown.size() > 1 ? "s " : " ";
    for (std::size_t i = 0; i < unknown.size(); ++i) message += (i ? ", " : "") + unknown[i];
    message += " (takes are the folder names under takes/ that hold a take.json";
    if (!ids.empty()) message += ", e.g. " + ids.front();
    throw Error(message + ")");
  }
  const std::set<std::string> wanted(take_ids.begin(), take_ids.end());
  std::erase_if(ids, [&](const std::string& id) { return !wanted.count(id); });
  return ids;  // capture order, as a whole-session run
}

nlohmann::json PrepReport::ToJson() const {
  nlohmann::json json;
  json["seconds"] = seconds;
  json["corpus"] = corpus.string();
  json["export_note"] = export_note;
  json["timing"] = timing;
  json["session_slide_gains"] = session_slide_gains;
  json["options"] = options;
  json["takes"] = nlohmann::json::array();
  for (const auto& take : takes)
    json["takes"].push_back({{"id", take.id}, {"ok", take.ok}, {"failed_stage", take.failed_stage},
                             {"error", take.error}, {"frames", take.frames},
                             {"filled_fraction", take.filled_fraction}, {"invalid_fraction", take.invalid_fraction},
                             {"missing_fraction", take.missing_fraction}, {"head_residual_mm", take.head_residual_mm},
                             {"sync_jitter_ms", take.sync_jitter_ms}, {"stages", take.stages}});
  return json;
}

PrepReport RunPrep(const std::filesystem::path& session_dir, const PrepOptions& options, const JobControl& job) {
  options.Check();
  const auto started = Clock::now();
  PrepReport report;
  report.options = PrepOptionTable().ToJson(options);
  StageTimes times;
  auto phase_started = started;
  const auto end_phase = [&](int phase, const std::string& name) {
    const auto now = Clock::now();
    report.timing["wall " + std::to_string(phase) + " " + name] = std::chrono::duration<double>(now - phase_started).count();
    phase_started = now;
  };
  const SessionContext context = LoadSessionContext(session_dir);
  const std::vector<std::string> ids = SelectPrepTakes(session_dir, options.take_ids);
  if (ids.empty()) throw Error("prep: " + session_dir.string() + " has no takes");
  // A subset of the session's takes (take_ids named some, not all).
  const std::vector<std::string> all_ids = options.take_ids.empty() ? ids : SessionTakeIds(session_dir);
  const bool subset = ids.size() < all_ids.size();
  std::vector<PrepTake> takes(ids.size());
  report.takes.resize(ids.size());

  // 1. Load and run the per-take stages up to the head frame in parallel.
  std::atomic<std::size_t> done{0};
  const int threads = options.threads > 0 ? options.threads : core::HardwareThreads();
  std::vector<nlohmann::json> slide_records(ids.size());
  core::ParallelFor(ids.size(), threads, [&](std::size_t i) {
    if (job.cancel.cancelled()) return;
    TakeReport& take_report = report.takes[i];
    take_report.id = ids[i];
    try {
      times.Time("load", [&] { takes[i] = LoadPrepTake(context, ids[i], options.unlabelled); });
      RunMarkerStages(takes[i], take_report, context, options, times, slide_records[i]);
    } catch (const Error& error) {
      MarkFailed(take_report, Stage::kIdentify, std::string("cannot load the take: ") + error.what());
    }
    job.Report("take " + std::to_string(++done) + "/" + std::to_string(ids.size()),
               0.3 * static_cast<double>(done) / static_cast<double>(ids.size()));
  });
  job.ThrowIfCancelled();
  end_phase(1, "load and head frame");

  // With a subset the other takes join the session's fits (slide gains, sync) through their take.json.
  const bool session_gains_wanted = options.head_frame.session_slide_gains && options.stages.count(Stage::kHeadFrame);
  std::vector<PrepTake> peers;
  if (subset && (session_gains_wanted || options.stages.count(Stage::kSync)))
    peers = LoadPeers(session_dir, all_ids, {ids.begin(), ids.end()});

  // 1b. The slide gains pooled over the session, then per take again in parallel: the head frame
  // with them (takes whose references slid), gaps and filter.
  HeadFrameSessionModel session_gains;
  if (session_gains_wanted) session_gains = PoolSlideGains(slide_records, peers, report);
  const HeadFrameSessionModel* given_gains = session_gains.slide_gains.empty() ? nullptr : &session_gains;
  done = 0;
  core::ParallelFor(ids.size(), threads, [&](std::size_t i) {
    if (job.cancel.cancelled()) return;
    RunCleanStages(takes[i], report.takes[i], context, options, times, given_gains, slide_records[i]);
    job.Report("gaps and filter " + std::to_string(++done) + "/" + std::to_string(ids.size()),
               0.3 + 0.3 * static_cast<double>(done) / static_cast<double>(ids.size()));
  });
  job.ThrowIfCancelled();
  end_phase(2, "session head frame, gaps and filter");

  // 3. Sync is fitted over the whole session (one clock model), then applied per take below. With
  // a subset the other takes join the fit, in capture order.
  std::optional<SessionSyncResult> fit;
  if (options.stages.count(Stage::kSync)) {
    std::vector<PrepTake*> ordered;
    std::size_t next_selected = 0, next_peer = 0;
    for (const auto& id : all_ids) {
      if (next_selected < ids.size() && ids[next_selected] == id) {
        if (report.takes[next_selected].ok) ordered.push_back(&takes[next_selected]);
        ++next_selected;
      } else if (next_peer < peers.size() && peers[next_peer].id == id) {
        ordered.push_back(&peers[next_peer++]);
      }
    }
    job.Report("sync", 0.65);
    try {
      fit = FitSessionSync(context, ordered, options.sync);
    } catch (const Error& error) {
      for (std::size_t i = 0; i < takes.size(); ++i) MarkFailed(report.takes[i], Stage::kSync, error.what());
    }
    end_phase(3, "sync fit");
  }

  // 4. Per take again, in parallel: cut the take's audio, labels, FAPs, take.json.
  auto finish_take = [&](std::size_t i) {
    TakeReport& take_report = report.takes[i];
    if (take_report.ok && fit && fit->failed_takes.count(take_report.id)) MarkFailed(take_report, Stage::kSync, fit->failed_takes.at(take_report.id));
    if (take_report.ok && fit) {
      take_report.sync_jitter_ms = fit->jitter_rms_ms;
      try {
        SyncSummary s;
        times.Time("sync cut", [&] { s = RunSync(takes[i], context, options.sync); });
        take_report.stages["sync"] = {{"offset_s", s.offset_s}, {"drift_ppm", s.drift_ppm},
                                      {"jitter_rms_ms", fit->jitter_rms_ms}, {"jitter_max_ms", fit->jitter_max_ms}};
      } catch (const Error& error) {
        MarkFailed(take_report, Stage::kSync, error.what());
      }
    }
    if (take_report.ok && options.stages.count(Stage::kLabels)) {
      try {
        LabelsSummary s;
        times.Time("labels", [&] { s = RunLabels(takes[i], context, options.labels); });
        take_report.stages["labels"] = {{"source", s.source.string()}, {"phones", s.phones}, {"words", s.words},
                                        {"coverage", s.coverage}};
      } catch (const Error& error) {
        MarkFailed(take_report, Stage::kLabels, error.what());
      }
    }
    if (take_report.ok && options.stages.count(Stage::kFaps)) {
      try {
        FapSummary s;
        times.Time("faps", [&] { s = RunFaps(takes[i], context, options.faps); });
        take_report.stages["faps"] = {{"complete_frames", s.complete_frames}, {"missing_values", s.missing_values}};
      } catch (const Error& error) {
        MarkFailed(take_report, Stage::kFaps, error.what());
      }
    }
    FillSampleFractions(takes[i], take_report);
    // What prep did stays with the take (atomic rewrite of take.json).
    if (!takes[i].take_dir.empty() && !takes[i].info.take_id.empty()) {
      takes[i].AddHistory(Stage::kPrep, {{"ok", take_report.ok}, {"failed_stage", take_report.failed_stage},
                                         {"error", take_report.error}, {"stages", take_report.stages},
                                         {"options", report.options}});
      try {
        times.Time("take.json", [&] { takes[i].info.Save(takes[i].take_dir / "take.json", /*durable=*/false); });
      } catch (const Error& error) {
        MarkFailed(take_report, Stage::kExport, std::string("cannot write take.json: ") + error.what());
      }
    }
  };
  done = 0;
  core::ParallelFor(takes.size(), threads, [&](std::size_t i) {
    if (job.cancel.cancelled()) return;
    finish_take(i);
    job.Report("labels and faps", 0.65 + 0.25 * static_cast<double>(++done) / static_cast<double>(takes.size()));
  });
  job.ThrowIfCancelled();
  end_phase(4, "per take (sync cut, labels, faps, take.json)");

  // 5. The corpus: every take that went through every stage. A subset goes only where it was sent
  // explicitly, so the session's own corpus is never replaced by part of it.
  const bool explicit_destination = options.export_h5 ? !options.corpus.empty() : !options.export_dir.empty();
  if (options.stages.count(Stage::kExport) && subset && !explicit_destination) {
    const auto prepared = std::count_if(report.takes.begin(), report.takes.end(), [](const TakeReport& t) { return t.ok; });
    report.export_note = "export skipped: " + std::to_string(ids.size()) + " of the session's " +
                         std::to_string(all_ids.size()) + " takes were selected (" + std::to_string(prepared) +
                         " prepared), and a corpus of them would replace the session's; name the destination "
                         "explicitly (facecap prep/export --out) to export them, or prepare every take";
    Log().info("prep: {}", report.export_note);
  } else if (options.stages.count(Stage::kExport)) {
    std::vector<const PrepTake*> ready;
    for (std::size_t i = 0; i < takes.size(); ++i)
      if (report.takes[i].ok) ready.push_back(&takes[i]);
    if (ready.empty()) throw Error("prep: no take of " + session_dir.string() + " is ready for the corpus (see the report)");
    const ExportOptions& exporting = options.export_split;
    job.Report("export", 0.92);
    if (options.export_h5) {
      report.corpus = options.corpus.empty() ? session_dir / "corpus.h5" : options.corpus;
      WriteCorpusH5(report.corpus, context, ready, exporting);
    }
    const auto export_dir = options.export_dir.empty() ? session_dir / "export" : options.export_dir;
    if (options.export_fap) WriteFapFiles(export_dir / "fap", context, ready, exporting);
    if (options.export_csv) WriteCorpusCsv(export_dir / "csv", context, ready, exporting);
  }
  end_phase(5, "export");
  // One flush for the hundreds of take.json and audio files written above (each was renamed into
  // place whole, so readers never saw a partial file).
  io::SyncFileSystem(session_dir);
  end_phase(6, "flush");
  times.AddTo(report.timing);
  report.seconds = SecondsSince(started);
  job.Report("done", 1.0);
  return report;
}

}  // namespace facecap::prep

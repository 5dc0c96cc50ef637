#pragma once
// Prep as one job: load a session, run the chosen stages on every take, or on the takes named in
// PrepOptions::take_ids (identify → head frame → gaps → filter → sync → labels → faps), record
// what each stage did in take.json, and export the corpus. Long work reports progress and can be
// cancelled; a take that fails a stage is reported (take, stage, reason) and left out of the
// corpus, the others go on.
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "prep/corpus_export.h"
#include "prep/fap_stage.h"
#include "prep/filter.h"
#include "prep/gap_fill.h"
#include "prep/head_frame.h"
#include "prep/identify.h"
#include "prep/labels_stage.h"
#include "prep/marker_artefacts.h"
#include "prep/sync_stage.h"
#include "prep/prep_take.h"

namespace facecap::prep {

// The prep stages are those of the take's life (core/take_info.h), so `--stages`, take.json
// history and the report use the same names.
using core::Stage;
// The stages prep runs, in pipeline order.
inline constexpr Stage kPrepStages[] = {Stage::kIdentify, Stage::kHeadFrame, Stage::kGaps, Stage::kFilter,
                                        Stage::kSync,     Stage::kLabels,    Stage::kFaps, Stage::kExport};
// "identify,head,gaps,filter,sync,labels,faps,export" or "all"; throws OptionsError naming the bad item.
std::set<Stage> ParseStages(const std::string& list);

// Every option of prep, each stage's own struct nested under its name. The one description of
// each (config name, flag, help, range) is PrepOptionTable() (prep/pipeline_options.h): the
// `facecap prep` / `facecap export` flags, `--config FILE`, the studio's Prep panel and the
// "options" JSON of the take history and the report all come from it (docs/options.md).
struct PrepOptions {
  std::set<Stage> stages = {Stage::kHeadFrame, Stage::kGaps,  Stage::kFilter, Stage::kSync,
                            Stage::kLabels,    Stage::kFaps,  Stage::kExport};
  bool unlabelled = false;                 // start from markers_unlabelled.c3d (identify runs)
  std::filesystem::path corpus;            // empty = <session>/corpus.h5
  bool export_h5 = true;                   // corpus.h5 (docs/corpus-format.md)
  bool export_fap = false;                 // <export_dir>/fap/<take>.fap (MPEG-4)
  bool export_csv = false;                 // <export_dir>/csv/<take>.csv + utterances.csv
  std::filesystem::path export_dir;        // empty = <session>/export
  int threads = 0;                         // 0 = hardware concurrency
  // Only these takes (folder names under takes/) are loaded, prepared and written; empty = all.
  // Unknown ids fail RunPrep before anything is written (Error naming them and the session).
  // The sync fit still uses every take's take.json (read only), so a selected take gets the same
  // clock model as in a whole-session run. The export of a subset would replace the session's
  // corpus with a partial one (and change its train/test split), so with a subset the export
  // stage writes only to a destination named explicitly (corpus / export_dir) and is otherwise
  // skipped, saying so in PrepReport::export_note.
  std::vector<std::string> take_ids;
  // Each stage's own options.
  IdentifyOptions identify;
  MarkerArtefactOptions marker_artefacts;  // jumps, swaps, spikes: repaired first in the head stage
  HeadFrameOptions head_frame;
  GapFillOptions gap_fill;                 // threads stays 1: prep's takes already run side by side
  // The filter's cut-off is lowered to 0.4 × a take's rate where it would reach Nyquist.
  FilterOptions filter;
  SyncOptions sync;
  // labels_dir (aligner output; empty = <session>/labels) and use_truth_transcription (labels
  // from truth/<take>/phones.TextGrid when there is no aligner output) are here.
  LabelsOptions labels;
  FapOptions faps;
  ExportOptions export_split;              // test sentences per emotion and the split's seed
  // Throws OptionsError naming the field: stages not empty, threads ≥ 0, take_ids without empty
  // or repeated ids, and each stage's own rules.
  void Check() const;
};

// Loads session.json, layout.json (or the layout session.json names), FAPU, the FAP map for the
// layout and the viseme map. Throws IoError/FormatError naming the file.
SessionContext LoadSessionContext(const std::filesystem::path& session_dir);
// Loads takes/<id>/take.json and its markers (markers.c3d, or markers_unlabelled.c3d), with the
// flags the studio saved beside the markers (take.json "studio") applied, so a sample filled or
// edited by hand reaches the corpus marked as such. Throws FormatError/IoError naming the file.
PrepTake LoadPrepTake(const SessionContext& context, const std::string& take_id, bool unlabelled);

struct TakeReport {
  std::string id;
  bool ok = true;
  std::string failed_stage, error;         // the first stage that failed, and why
  std::int64_t frames = 0;
  double filled_fraction = 0.0, invalid_fraction = 0.0, missing_fraction = 0.0;
  double head_residual_mm = 0.0;           // median per-frame RMS of the reference fit
  double sync_jitter_ms = 0.0;
  nlohmann::json stages = nlohmann::json::object();  // per stage: its summary
};

struct PrepReport {
  std::vector<TakeReport> takes;
  std::filesystem::path corpus;            // empty when not exported
  std::string export_note;                 // why the export stage was skipped (a take subset), else empty
  double seconds = 0.0;
  // Where the time went, in seconds. "wall <n> <phase>": each phase in order (1 load and head
  // frame, 2 session head frame, gaps and filter, 3 sync fit, 4 per take (sync cut, labels, faps,
  // take.json), 5 export, 6 flush);
  // "stage <name>": that stage's calls summed over the takes ("load", "identify", "head", "gaps",
  // "filter", "sync cut", "labels", "faps", "take.json"). Takes run side by side on the threads,
  // so a phase's stages add up to about threads × its wall time.
  std::map<std::string, double> timing;
  // The options the run used (PrepOptionTable's JSON), as written into each take's history.
  nlohmann::json options = nlohmann::json::object();
  // The slide gains pooled over the session (prep/head_frame_session_gains.h): {"takes": n
  // prepared here that fitted gains, "recorded_takes": other takes whose take.json fits joined,
  // "gains": {reference: 3 × 3}}; null when head_frame.session_slide_gains is off.
  nlohmann::json session_slide_gains;
  nlohmann::json ToJson() const;
};

// The takes RunPrep prepares: every take of the session in capture order, or those of `take_ids`
// (in capture order). Throws Error naming the unknown ids and the session.
std::vector<std::string> SelectPrepTakes(const std::filesystem::path& session_dir,
                                         const std::vector<std::string>& take_ids);

PrepReport RunPrep(const std::filesystem::path& session_dir, const PrepOptions& options, const JobControl& job = {});

}  // namespace facecap::prep

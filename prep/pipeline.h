#pragma once
// Prep as one job: load a session, run the chosen stages on every take (identify → head frame →
// gaps → filter → sync → labels → faps), record what each stage did in take.json, and export the
// corpus. Long work reports progress and can be cancelled; a take that fails a stage is reported
// (take, stage, reason) and left out of the corpus, the others go on.
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "prep/prep_take.h"

namespace facecap::prep {

enum class Stage { kIdentify, kHeadFrame, kGaps, kFilter, kSync, kLabels, kFaps, kExport };
const char* ToString(Stage stage);
// "identify,head,gaps,filter,sync,labels,faps,export" or "all"; throws OptionsError naming the bad item.
std::set<Stage> ParseStages(const std::string& list);

struct PrepOptions {
  std::set<Stage> stages = {Stage::kHeadFrame, Stage::kGaps,  Stage::kFilter, Stage::kSync,
                            Stage::kLabels,    Stage::kFaps,  Stage::kExport};
  bool unlabelled = false;                 // start from markers_unlabelled.c3d (identify runs)
  std::filesystem::path labels_dir;        // aligner output; empty = <session>/labels
  bool use_truth_transcription = false;    // labels from truth/<take>/phones.TextGrid when no aligner output
  std::filesystem::path corpus;            // empty = <session>/corpus.h5
  bool export_h5 = true;                   // corpus.h5 (docs/corpus-format.md)
  bool export_fap = false;                 // <export_dir>/fap/<take>.fap (MPEG-4)
  bool export_csv = false;                 // <export_dir>/csv/<take>.csv + utterances.csv
  std::filesystem::path export_dir;        // empty = <session>/export
  int test_sentences_per_emotion = 10;
  int threads = 0;                         // 0 = hardware concurrency
  void Check() const;
};

// Loads session.json, layout.json (or the layout session.json names), FAPU, the FAP map for the
// layout and the viseme map. Throws IoError/FormatError naming the file.
SessionContext LoadSessionContext(const std::filesystem::path& session_dir);
// Loads takes/<id>/markers.c3d (or markers_unlabelled.c3d) and take.json.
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
  double seconds = 0.0;
  nlohmann::json ToJson() const;
};

PrepReport RunPrep(const std::filesystem::path& session_dir, const PrepOptions& options, const JobControl& job = {});

}  // namespace facecap::prep

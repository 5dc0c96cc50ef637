#include "prep/pipeline_options.h"

#include <string>
#include <vector>

#include "core/speech/viseme_map.h"

namespace facecap::prep {
namespace {

using core::OptionTable;

OptionTable<IdentifyOptions> IdentifyTable() {
  OptionTable<IdentifyOptions> t;
  t.Add("gate_mm", &IdentifyOptions::gate_mm, "--gate",
        "Gate around a marker's prediction; below half the closest marker spacing, else neighbours swap")
      .Unit("mm").Above(0).AtMost(100);
  t.Add("registration_tolerance_mm", &IdentifyOptions::registration_tolerance_mm, "--registration-tolerance",
        "Mean residual a rigid fit of the neutral template must reach to accept a registration")
      .Unit("mm").Above(0).AtMost(100);
  t.Add("min_track_frames", &IdentifyOptions::min_track_frames, "--min-track-frames",
        "Unlabelled tracks shorter than this are taken only very close to a prediction (short tracks are mostly ghosts)")
      .Unit("frames").AtLeast(0);
  t.Add("repair_swaps", &IdentifyOptions::repair_swaps, "--repair-swaps",
        "Labelled takes: detect and undo label swaps (--no-repair-swaps leaves them as recorded)");
  return t;
}

OptionTable<HeadFrameOptions> HeadFrameTable() {
  OptionTable<HeadFrameOptions> t;
  t.Add("bone_tolerance_mm", &HeadFrameOptions::bone_tolerance_mm, "--bone-tolerance",
        "Largest accepted change of a reference pair's distance from its neutral distance (QTM's default is 5)")
      .Unit("mm").Above(0);
  t.Add("min_references", &HeadFrameOptions::min_references, "--min-references",
        "Fewest agreeing reference markers a frame needs for a head pose")
      .AtLeast(3);
  t.Add("slide_handling", &HeadFrameOptions::slide_handling, "--slide-handling",
        "Refit frames whose reference markers slid on the skin (forehead with the brows) on the references and "
        "still facial anchors that agree (--no-slide-handling keeps the plain rigid fit)");
  t.Add("slide_window_s", &HeadFrameOptions::slide_window_s, "--slide-window",
        "Half-width of the moving average over reference pair distances that detects a slide")
      .Unit("s").AtLeast(0).AtMost(2);
  t.Add("slide_threshold", &HeadFrameOptions::slide_threshold, "--slide-threshold",
        "A smoothed pair distance this many times its own noise away from neutral counts as a slide")
      .Above(0);
  t.Add("slide_smoothing_s", &HeadFrameOptions::slide_smoothing_s, "--slide-smoothing",
        "Half-width of the moving average over the slide correction added to the per-frame pose")
      .Unit("s").AtLeast(0).AtMost(2);
  t.Add("anchor_max_spread_mm", &HeadFrameOptions::anchor_max_spread_mm, "--anchor-max-spread",
        "Facial markers whose distance to two references varies at most this much (RMS) arbitrate slides; 0 uses none")
      .Unit("mm").AtLeast(0);
  t.Add("slide_model", &HeadFrameOptions::slide_model, "--slide-model",
        "In takes whose references slide, model each reference's slide as linear in its nearest facial markers' "
        "displacement (the brows for a forehead), fitted with the poses, and use it in every frame "
        "(--no-slide-model keeps the refits of sliding frames)");
  t.Add("slide_model_drivers", &HeadFrameOptions::slide_model_drivers, "--slide-model-drivers",
        "Facial markers nearest to a reference whose displacement drives its modelled slide")
      .AtLeast(1).AtMost(10);
  t.Add("slide_model_driver_max_mm", &HeadFrameOptions::slide_model_driver_max_mm, "--slide-model-driver-max",
        "Only facial markers this close to a reference (in the layout) drive its modelled slide; with none it stays rigid")
      .Unit("mm").Above(0);
  t.Add("session_slide_gains", &HeadFrameOptions::session_slide_gains, "--session-slide-gains",
        "Pool the slide model's gains over the takes prepared together (and the other takes' recorded fits) and pose "
        "each sliding take again with them (--no-session-slide-gains keeps each take's own gains)");
  return t;
}

OptionTable<MarkerArtefactOptions> MarkerArtefactTable() {
  using O = MarkerArtefactOptions;
  OptionTable<O> t;
  t.Add("enabled", &O::enabled, "--marker-artefacts",
        "Before the head frame, repair whole-face jumps and label swaps and turn spikes into gaps "
        "(--no-marker-artefacts keeps the markers as recorded)");
  t.Add("repair_jumps", &O::repair_jumps, "--repair-jumps",
        "Remove the common rigid motion of frames where every marker jumped together (a calibration bump)");
  t.Add("jump_max_frames", &O::jump_max_frames, "--jump-max-frames", "Longest whole-face jump looked for")
      .Unit("frames").AtLeast(1).AtMost(30);
  t.Add("jump_min_mm", &O::jump_min_mm, "--jump-min",
        "RMS displacement of the markers by the common motion that counts as a jump").Unit("mm").Above(0);
  t.Add("jump_k", &O::jump_k, "--jump-k",
        "A jump's steps in and out stand this many robust scales above the frame-to-frame motion's wobble").Above(0);
  t.Add("jump_min_share", &O::jump_min_share, "--jump-min-share",
        "Share of the markers the common motion must explain (the rest may move on the face)").Above(0).AtMost(1);
  t.Add("repair_swaps", &O::repair_swaps, "--repair-label-swaps",
        "Exchange back the labels of two markers between two boundaries where both trajectories get smoother so");
  t.Add("swap_max_distance_mm", &O::swap_max_distance_mm, "--swap-max-distance",
        "Only markers closer than this at a boundary are swap candidates").Unit("mm").Above(0);
  t.Add("swap_margin_k", &O::swap_margin_k, "--swap-margin",
        "Both trajectories must improve by this many noise scales (or swap_min_gain_mm) at a boundary").Above(0);
  t.Add("swap_min_gain_mm", &O::swap_min_gain_mm, "--swap-min-gain",
        "Smallest improvement of both trajectories at a swap boundary").Unit("mm").Above(0);
  t.Add("swap_max_frames", &O::swap_max_frames, "--swap-max-frames",
        "A swap boundary without a second one within this many frames is left as recorded").Unit("frames").AtLeast(1);
  t.Add("remove_spikes", &O::remove_spikes, "--remove-spikes",
        "Turn short runs far from the prediction of their neighbours on both sides into gaps");
  t.Add("spike_max_frames", &O::spike_max_frames, "--spike-max-frames", "Longest spike looked for")
      .Unit("frames").AtLeast(1).AtMost(30);
  t.Add("spike_k", &O::spike_k, "--spike-k",
        "A spike sample is this many robust noise scales (times the prediction's noise gain) off").Above(0);
  t.Add("spike_min_mm", &O::spike_min_mm, "--spike-min", "… and at least this far off").Unit("mm").AtLeast(0);
  t.Add("support_k", &O::support_k, "--artefact-support-k",
        "The neighbours either side must fit their own smooth curve within this many noise scales (RMS)").Above(0);
  return t;
}

OptionTable<FilterOptions> FilterTable() {
  OptionTable<FilterOptions> t;
  t.Add("order", &FilterOptions::order, "--filter-order",
        "Butterworth order of one pass (the zero-phase filter runs it forwards and backwards)")
      .AtLeast(1).AtMost(8);
  t.Add("cutoff_hz", &FilterOptions::cutoff_hz, "--cutoff",
        "Low-pass cut-off; lowered to 0.4 x a take's frame rate where it would reach Nyquist")
      .Unit("Hz").Above(0);
  return t;
}

OptionTable<SyncOptions> SyncTable() {
  OptionTable<SyncOptions> t;
  t.Add("channel", &SyncOptions::channel, "--sync-channel",
        "0-based audio channel with the sync signal; -1 = session.json's sync_channel")
      .AtLeast(-1);
  t.AddEnum("mode", &SyncOptions::mode, "--sync-mode",
            "What to search the sync channel for: auto tries pulses per frame, then start/stop pulses, then LTC",
            {{"auto", SyncOptions::kAuto}, {"pulses", SyncOptions::kPulses}, {"start-stop", SyncOptions::kStartStop},
             {"ltc", SyncOptions::kLtc}});
  t.Add("max_jitter_ms", &SyncOptions::max_jitter_ms, "--max-jitter",
        "A file whose worst edge residual exceeds this fails (a wrong match leaves residuals of a frame period)")
      .Unit("ms").Above(0);
  t.Add("min_train_pulses", &SyncOptions::min_train_pulses, "--min-train-pulses",
        "A regular run of at least this many pulses is a capture (speech on the channel can mimic a few)")
      .AtLeast(2);
  t.Add("isolation_s", &SyncOptions::isolation_s, "--sync-isolation",
        "Start/stop pulses stand alone: no other edge within this long")
      .Unit("s").Above(0);
  return t;
}

OptionTable<LabelsOptions> LabelsTable() {
  OptionTable<LabelsOptions> t;
  t.Add("labels_dir", &LabelsOptions::labels_dir, "--labels",
        "Folder with forced-aligner output (empty = SESSION/labels); MFA's output of an aligner export, with its "
        "facecap_aligner.json copied in, is read per take in take time (docs/aligner.md)");
  t.Add("use_truth_transcription", &LabelsOptions::use_truth_transcription, "--truth-labels",
        "Without aligner output, use the session's own transcription (truth/<take>/phones.TextGrid)");
  t.Add("phone_tier_names", &LabelsOptions::phone_tier_names, "--phone-tiers",
        "Phone tier names, tried in order (each also matches \"<speaker> - <name>\", any case)");
  t.Add("word_tier", &LabelsOptions::word_tier, "--word-tier", "Word tier name (a missing word tier is not an error)");
  std::vector<std::pair<std::string, core::PhoneSet>> sets;
  for (core::PhoneSet set : core::kAllPhoneSets) sets.emplace_back(core::ToString(set), set);
  t.AddEnum("phone_set", &LabelsOptions::phone_set, "--labels-phone-set",
            "The aligner's phone set for per-recording label files (an aligner export's manifest names its own)",
            sets);
  t.Add("detect_phone_set", &LabelsOptions::detect_phone_set, "--detect-phone-set",
        "When phones are unknown to the phone set, use the first other set that maps them all (reported)");
  t.Add("fallback_class", &LabelsOptions::fallback_class, "--fallback-class",
        "Map phones unknown to the phone set to this viseme class with a warning instead of failing the take")
      .Unset("unknown phones fail the take");
  t.Add("min_coverage", &LabelsOptions::min_coverage, "--min-coverage",
        "Share of the take the labels must span, first to last labelled interval")
      .AtLeast(0).AtMost(1);
  t.Add("max_duration_mismatch_s", &LabelsOptions::max_duration_mismatch_s, "--max-duration-mismatch",
        "Per-take aligner output: how far its end may be from the exported wav's duration")
      .Unit("s").AtLeast(0);
  return t;
}

OptionTable<FapOptions> FapTable() {
  OptionTable<FapOptions> t;
  t.Add("neutral_from_first_frames", &FapOptions::neutral_from_first_frames, "--neutral-from-first-frames",
        "Neutral face from the take's first frames instead of the layout's measured neutral positions");
  t.Add("neutral_window_s", &FapOptions::neutral_window_s, "--neutral-window",
        "Length of the rest window at the take's start used as the neutral face (with --neutral-from-first-frames)")
      .Unit("s").Above(0);
  return t;
}

OptionTable<ExportOptions> ExportTable() {
  OptionTable<ExportOptions> t;
  t.Add("test_sentences_per_emotion", &ExportOptions::test_sentences_per_emotion, "--test-sentences",
        "Test sentences per emotion held out of training (an emotion keeps at least one for training)")
      .AtLeast(0);
  t.Add("split_seed", &ExportOptions::split_seed, "--split-seed", "Seed of the corpus's train/test split");
  return t;
}

std::vector<std::string> StageNames() {
  std::vector<std::string> names;
  for (Stage stage : kPrepStages) names.push_back(core::ToString(stage));
  names.push_back("all");
  return names;
}

OptionTable<PrepOptions> BuildPrepTable() {
  OptionTable<PrepOptions> t("prep");
  core::OptionRow<PrepOptions> stages;
  stages.name = "stages";
  stages.flag = "--stages";
  stages.help = "Stages to run, in pipeline order whatever the order given (all = every stage)";
  stages.kind = core::OptionKind::kList;
  stages.choices = StageNames();
  stages.get = [](const PrepOptions& o) {
    nlohmann::json list = nlohmann::json::array();
    for (Stage stage : kPrepStages)
      if (o.stages.count(stage)) list.push_back(core::ToString(stage));
    return list;
  };
  stages.set = [](PrepOptions& o, const nlohmann::json& v) {
    std::string text;
    for (const auto& item : v) text += (text.empty() ? "" : ",") + item.get<std::string>();
    o.stages = text.empty() ? std::set<Stage>{} : ParseStages(text);
  };
  t.AddCustom(std::move(stages));
  t.Add("unlabelled", &PrepOptions::unlabelled, "--unlabelled",
        "Start from markers_unlabelled.c3d and identify the markers (adds the identify stage)");
  t.Add("take_ids", &PrepOptions::take_ids, "--takes",
        "Only these takes, e.g. s001-happy-1,s002-happy-1 (empty = all). Sync still fits over every take; the "
        "corpus is then written only to a destination named explicitly");
  t.Add("threads", &PrepOptions::threads, "--threads", "Worker threads (0 = every core)").AtLeast(0);
  t.Nest("identify", &PrepOptions::identify, IdentifyTable());
  t.Nest("marker_artefacts", &PrepOptions::marker_artefacts, MarkerArtefactTable());
  t.Nest("head_frame", &PrepOptions::head_frame, HeadFrameTable());
  t.Nest("gap_fill", &PrepOptions::gap_fill, GapFillOptionTable());
  t.Nest("filter", &PrepOptions::filter, FilterTable());
  t.Nest("sync", &PrepOptions::sync, SyncTable());
  t.Nest("labels", &PrepOptions::labels, LabelsTable());
  t.Nest("faps", &PrepOptions::faps, FapTable());
  t.Nest("export", &PrepOptions::export_split, ExportTable());
  // Where the export goes: `--out` of prep and export (whose meaning depends on --format) sets
  // these, so they have no flag of their own.
  t.Add("export_h5", &PrepOptions::export_h5, "", "Write the corpus as HDF5 (docs/corpus-format.md)");
  t.Add("export_fap", &PrepOptions::export_fap, "", "Write one MPEG-4 .fap file per take into export_dir/fap");
  t.Add("export_csv", &PrepOptions::export_csv, "", "Write CSV per take and utterances.csv into export_dir/csv");
  t.Add("corpus", &PrepOptions::corpus, "", "The corpus file (empty = SESSION/corpus.h5)");
  t.Add("export_dir", &PrepOptions::export_dir, "", "Folder of the .fap and CSV exports (empty = SESSION/export)");
  return t;
}

}  // namespace

const core::OptionTable<GapFillOptions>& GapFillOptionTable() {
  static const OptionTable<GapFillOptions> table = [] {
    OptionTable<GapFillOptions> t("gap_fill");
    t.Add("max_gap_s", &GapFillOptions::max_gap_s, "--max-gap", "Longest gap filled; longer ones stay missing")
        .Unit("s").AtLeast(0);
    t.Add("pchip_max_gap_s", &GapFillOptions::pchip_max_gap_s, "--pchip-max-gap",
          "Gaps up to this long are filled by PCHIP without a validation contest")
        .Unit("s").AtLeast(0);
    t.AddEnum("method", &GapFillOptions::method, "--method",
              "auto (per gap, the method with the lowest error on validation gaps cut from the take), pchip, pca, "
              "rigid or pattern",
              {{"auto", GapFillOptions::Method::kAuto},
               {"pchip", GapFillOptions::Method::kPchip},
               {"pca", GapFillOptions::Method::kPca},
               {"rigid", GapFillOptions::Method::kRigid},
               {"pattern", GapFillOptions::Method::kPattern}});
    t.Add("markers", &GapFillOptions::markers, "--markers",
          "Fill only these markers' gaps, e.g. UpperLipMid,Chin (empty = every marker)");
    t.Add("donors", &GapFillOptions::donors, "--donors",
          "Donor markers of the rigid and pattern fills, e.g. Nose,LeftEar,RightEar (empty = the best by how "
          "steadily they move with the marker; rigid needs at least 3)");
    t.Add("pca_variance", &GapFillOptions::pca_variance, "--pca-variance",
          "Variance share the PCA keeps when it cannot be validated (also one of the shares tried)")
        .Above(0).AtMost(1);
    t.Add("pca_components", &GapFillOptions::pca_components, "--pca-components",
          "A fixed number of PCA components (0 = validated variance shares)")
        .AtLeast(0);
    t.Add("validation_gaps", &GapFillOptions::validation_gaps, "--validation-gaps",
          "Artificial gaps each gap's choice is judged on")
        .AtLeast(1);
    t.Add("window_s", &GapFillOptions::window_s, "--window",
          "Methods learn from the gap +- this long (or 10 gap lengths)")
        .Unit("s").Above(0);
    t.Add("min_training_frames", &GapFillOptions::min_training_frames, "--pca-min-frames",
          "The PCA needs at least this many frames where the marker and its donors are usable")
        .AtLeast(3);
    return t;
  }();
  return table;
}

const core::OptionTable<PrepOptions>& PrepOptionTable() {
  static const OptionTable<PrepOptions> table = BuildPrepTable();
  return table;
}

}  // namespace facecap::prep

// facecap prep SESSION: raw takes → training corpus (docs/corpus-format.md), with a per-take
// summary table; facecap export SESSION --format h5|fap|csv: the same pipeline ending in the
// chosen export formats; facecap export SESSION --format aligner --out DIR: a corpus for the
// Montreal Forced Aligner (docs/aligner.md), whose output prep --labels reads back.
#include <algorithm>
#include <cstdio>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "apps/facecap/cli_common.h"
#include "apps/facecap/option_flags.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/output_paths.h"
#include "prep/aligner_export.h"
#include "prep/pipeline.h"
#include "prep/pipeline_options.h"
#include "workflows/prep_workflow.h"

namespace facecap::cli {
namespace {

std::string FormatSeconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f s", seconds);
  return text;
}

void PrintReport(const prep::PrepReport& report) {
  std::printf("%-22s %7s %8s %8s %8s %10s %10s  %s\n", "take", "frames", "filled%", "invalid%", "missing%",
              "head mm", "sync ms", "result");
  int ok = 0;
  for (const auto& take : report.takes) {
    ok += take.ok ? 1 : 0;
    std::printf("%-22s %7lld %8.2f %8.2f %8.2f %10.3f %10.3f  %s\n", take.id.c_str(), static_cast<long long>(take.frames),
                100 * take.filled_fraction, 100 * take.invalid_fraction, 100 * take.missing_fraction,
                take.head_residual_mm, take.sync_jitter_ms,
                take.ok ? "ok" : (take.failed_stage + ": " + take.error).c_str());
  }
  std::printf("%d of %zu takes prepared in %.2f s%s%s\n", ok, report.takes.size(), report.seconds,
              report.corpus.empty() ? "" : "; corpus ", report.corpus.c_str());
  if (!report.export_note.empty()) std::printf("%s\n", report.export_note.c_str());
  // Where the time went (wall per phase; per stage summed over the takes, which run side by side).
  std::string phases, stages;
  for (const auto& [name, seconds] : report.timing) {
    const bool wall = name.rfind("wall ", 0) == 0;
    std::string& list = wall ? phases : stages;
    // "wall 2 sync fit" → "sync fit", "stage head" → "head"
    const std::string shown = wall ? name.substr(name.find(' ', 5) + 1) : name.substr(name.find(' ') + 1);
    list += (list.empty() ? "" : ", ") + shown + " " + FormatSeconds(seconds);
  }
  if (!phases.empty()) std::printf("time: %s\nsummed over takes: %s\n", phases.c_str(), stages.c_str());
}

struct PrepArgs {
  std::string session, out, report, format;
  std::string phone_set = "ipa";  // aligner export only
  bool quiet = false, force = false;
  // Every prep option, from prep::PrepOptionTable() (the gaps stage's named as in `facecap fill`).
  OptionFlags options;
};

// The files and folders this run will write, checked before any work (core/io/output_paths.h).
void CheckPrepOutputs(const PrepArgs& args, const prep::PrepOptions& options) {
  const std::filesystem::path session = args.session;
  const io::OutputCheck check{"--out", {session}, args.force};
  // A subset of takes is exported only to a destination named explicitly (prep/pipeline.h).
  const bool exports = options.stages.count(prep::Stage::kExport) > 0 &&
                       (options.take_ids.empty() || !options.corpus.empty() || !options.export_dir.empty());
  if (exports && options.export_h5) io::CheckOutputFile(options.corpus.empty() ? session / "corpus.h5" : options.corpus, check);
  if (exports && (options.export_fap || options.export_csv)) {
    const std::filesystem::path dir = options.export_dir.empty() ? session / "export" : options.export_dir;
    if (options.export_fap) io::CheckOutputFolder(dir / "fap", check);
    if (options.export_csv) io::CheckOutputFolder(dir / "csv", check);
  }
  if (!args.report.empty()) io::CheckOutputFile(args.report, {"--report", {session}, args.force});
}

// Runs prep with `options` (resolved from the config file and flags, the command's own settings
// applied).
void Run(const PrepArgs& args, prep::PrepOptions options) {
  if (options.unlabelled) options.stages.insert(prep::Stage::kIdentify);
  OptionFlags::CheckNamingFlags(prep::PrepOptionTable(), options);
  CheckPrepOutputs(args, options);
  JobControl job;
  if (!args.quiet) job.progress = ProgressPrinter("prep");
  const workflows::PrepWorkflowReport result = workflows::RunPrepWorkflow(args.session, options, job);
  const prep::PrepReport& report = result.prep;
  if (!args.quiet) EndProgressLine();
  PrintReport(report);
  if (!args.report.empty()) io::WriteFileAtomically(args.report, report.ToJson().dump(2) + "\n");
  if (!result.catalog_warning.empty()) std::fprintf(stderr, "facecap: warning: %s\n", result.catalog_warning.c_str());
  int failed = 0;
  for (const auto& take : report.takes) failed += take.ok ? 0 : 1;
  if (failed == static_cast<int>(report.takes.size())) throw Error("prep: no take could be prepared");
}

void RunAlignerExport(const PrepArgs& args, const CLI::App& command) {
  // The aligner export runs no prep stage: of prep's options only --takes applies.
  for (const auto& row : prep::PrepOptionTable().rows())
    if (!row.flag.empty() && row.name != "take_ids" && command.count(row.flag) > 0)
      throw Error("export --format aligner: " + row.flag + " does not apply (the export runs no prep stage)");
  if (command.count("--config") > 0)
    throw Error("export --format aligner: --config does not apply (the export runs no prep stage)");
  if (args.out.empty()) throw Error("export --format aligner needs --out DIR, the folder to write the aligner's corpus into");
  io::CheckOutputFolder(args.out, {"--out", {args.session}, args.force});
  if (!args.report.empty()) io::CheckOutputFile(args.report, {"--report", {args.session}, args.force});
  prep::AlignerExportOptions options;
  options.out_dir = args.out;
  options.take_ids = args.options.Resolve(prep::PrepOptionTable(), prep::PrepOptions{}).take_ids;
  const auto set = core::ParsePhoneSet(args.phone_set);
  if (!set) throw Error("export: unknown --phone-set \"" + args.phone_set + "\" (espeak-sv, sampa-sv, ipa, arpabet)");
  options.phone_set = *set;
  JobControl job;
  if (!args.quiet) job.progress = ProgressPrinter("export");
  const prep::AlignerExportSummary summary = prep::ExportForAligner(args.session, options, job);
  if (!args.quiet) EndProgressLine();
  double seconds_of_audio = 0;
  for (const auto& take : summary.takes) seconds_of_audio += take.wav_duration_s();
  std::printf("%zu takes (%.1f s of speech) exported for the aligner into %s in %.2f s; manifest %s\n",
              summary.takes.size(), seconds_of_audio, (summary.out_dir / summary.speaker).c_str(), summary.seconds,
              summary.manifest.c_str());
  for (const auto& skipped : summary.skipped) std::printf("skipped %s: %s\n", skipped.id.c_str(), skipped.reason.c_str());
  if (!summary.removed.empty()) std::printf("removed %zu files of the earlier export\n", summary.removed.size());
  // swedish_mfa's dictionary is IPA; another phone set means the user's own dictionary and model.
  const std::string models = options.phone_set == core::PhoneSet::kIpa
                                 ? std::string("swedish_mfa swedish_mfa")
                                 : std::string("DICTIONARY(") + core::ToString(options.phone_set) + ") ACOUSTIC_MODEL";
  std::printf("next: mfa align %s %s OUT; cp %s OUT/; facecap prep %s --labels OUT (docs/aligner.md)\n",
              summary.out_dir.c_str(), models.c_str(), summary.manifest.c_str(), args.session.c_str());
  if (!args.report.empty()) io::WriteFileAtomically(args.report, io::ReadFileBytes(summary.manifest));
}

void AddCommonOptions(CLI::App* command, PrepArgs& args) {
  command->add_option("SESSION", args.session, "Session folder")->required()->check(CLI::ExistingDirectory);
  command->add_option("--report", args.report, "Write the per-take report, with the options used, as JSON");
  command->add_flag("--quiet", args.quiet, "No progress bar");
  AddForceFlag(command, args.force);
  // Prep's options, grouped by stage as docs/options.md lists them.
  const auto& table = prep::PrepOptionTable();
  std::set<std::string> run_rows, stage_rows;
  for (const auto& row : table.rows()) (row.name.find('.') == std::string::npos ? run_rows : stage_rows).insert(row.name);
  args.options.Add(command, table, "Prep", stage_rows);
  // The stages in the table's order (each stage's rows are named "stage.option").
  std::vector<std::string> stages;
  for (const auto& row : table.rows()) {
    if (row.name.find('.') == std::string::npos) continue;
    const std::string stage = row.name.substr(0, row.name.find('.'));
    if (std::find(stages.begin(), stages.end(), stage) == stages.end()) stages.push_back(stage);
  }
  for (const auto& stage : stages) {
    std::set<std::string> others;
    for (const auto& row : table.rows())
      if (row.name.rfind(std::string(stage) + ".", 0) != 0) others.insert(row.name);
    args.options.Add(command, table, std::string("Prep options: ") + stage, others);
  }
  args.options.AddConfig(command, "prep");
}

}  // namespace

void AddPrepCommands(CLI::App& app) {
  auto* prep_command = app.add_subcommand("prep", "Prepare a session: head frame, gaps, filter, sync, labels, FAPs, corpus.h5");
  auto args = std::make_shared<PrepArgs>();
  AddCommonOptions(prep_command, *args);
  prep_command->add_option("--out", args->out, "Corpus file (default SESSION/corpus.h5; config key corpus)");
  prep_command->callback([args] {
    prep::PrepOptions options = args->options.Resolve(prep::PrepOptionTable(), prep::PrepOptions{});
    if (!args->out.empty()) options.corpus = args->out;
    Run(*args, options);
  });

  auto* export_command = app.add_subcommand(
      "export", "Prepare a session and export it: corpus.h5, MPEG-4 .fap files or CSV; or a corpus for the Montreal "
                "Forced Aligner (--format aligner)");
  auto export_args = std::make_shared<PrepArgs>();
  AddCommonOptions(export_command, *export_args);
  export_command->add_option("--format", export_args->format,
                             "h5, fap or csv; or aligner: a corpus for the Montreal Forced Aligner (docs/aligner.md)")
      ->required()
      ->check(CLI::IsMember({"h5", "fap", "csv", "aligner"}));
  export_command->add_option("--out", export_args->out,
                             "h5: the corpus file; fap/csv: the folder (default SESSION/export); aligner: the folder "
                             "(required; empty, new, or an earlier aligner export of this session)");
  export_command->add_option("--phone-set", export_args->phone_set,
                             "aligner: the phone set of the dictionary you align with, recorded for prep --labels "
                             "(ipa for swedish_mfa; espeak-sv, sampa-sv, arpabet)")
      ->capture_default_str();
  export_command->callback([export_args, export_command] {
    if (export_args->format == "aligner") return RunAlignerExport(*export_args, *export_command);
    if (export_command->count("--phone-set") > 0) throw Error("export: --phone-set applies to --format aligner only");
    prep::PrepOptions options = export_args->options.Resolve(prep::PrepOptionTable(), prep::PrepOptions{});
    options.stages.insert(prep::Stage::kExport);
    options.export_h5 = export_args->format == "h5";
    options.export_fap = export_args->format == "fap";
    options.export_csv = export_args->format == "csv";
    if (!export_args->out.empty()) (options.export_h5 ? options.corpus : options.export_dir) = export_args->out;
    Run(*export_args, options);
  });
}

}  // namespace facecap::cli

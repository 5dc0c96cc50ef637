// facecap prep SESSION: raw takes → training corpus (docs/corpus-format.md), with a per-take
// summary table; facecap export SESSION --format h5|fap|csv: the same pipeline ending in the
// chosen export formats.
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "prep/pipeline.h"
#include "workflows/prep_workflow.h"

namespace facecap::cli {
namespace {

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
}

struct PrepArgs {
  std::string session, stages = "head,gaps,filter,sync,labels,faps,export", labels, out, report, format;
  std::vector<std::string> takes;
  bool unlabelled = false, truth_labels = false, quiet = false;
  int test_sentences = 10;
};

void Run(const PrepArgs& args, prep::PrepOptions options) {
  options.unlabelled = args.unlabelled;
  if (args.unlabelled) options.stages.insert(prep::Stage::kIdentify);
  options.labels_dir = args.labels;
  options.use_truth_transcription = args.truth_labels;
  options.corpus = args.out;
  options.test_sentences_per_emotion = args.test_sentences;
  options.take_ids = args.takes;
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

void AddCommonOptions(CLI::App* command, PrepArgs& args) {
  command->add_option("SESSION", args.session, "Session folder")->required()->check(CLI::ExistingDirectory);
  command->add_option("--labels", args.labels, "Folder with forced-aligner output (default SESSION/labels)");
  command->add_flag("--truth-labels", args.truth_labels,
                    "Without aligner output, use the session's own transcription (truth/<take>/phones.TextGrid)");
  command->add_flag("--unlabelled", args.unlabelled, "Start from markers_unlabelled.c3d and identify the markers");
  command->add_option("--test-sentences", args.test_sentences, "Test sentences per emotion")->capture_default_str();
  command->add_option("--takes", args.takes,
                      "Only these takes, e.g. s001-happy-1,s002-happy-1 (default all). Sync still fits over "
                      "every take; the corpus is then written only to an --out given explicitly")
      ->delimiter(',');
  command->add_option("--report", args.report, "Write the per-take report as JSON");
  command->add_flag("--quiet", args.quiet, "No progress bar");
}

}  // namespace

void AddPrepCommands(CLI::App& app) {
  auto* prep_command = app.add_subcommand("prep", "Prepare a session: head frame, gaps, filter, sync, labels, FAPs, corpus.h5");
  auto args = std::make_shared<PrepArgs>();
  AddCommonOptions(prep_command, *args);
  prep_command->add_option("--stages", args->stages, "identify,head,gaps,filter,sync,labels,faps,export or all")
      ->capture_default_str();
  prep_command->add_option("--out", args->out, "Corpus file (default SESSION/corpus.h5)");
  prep_command->callback([args] {
    prep::PrepOptions options;
    options.stages = prep::ParseStages(args->stages);
    Run(*args, options);
  });

  auto* export_command = app.add_subcommand("export", "Prepare a session and export it: corpus.h5, MPEG-4 .fap files or CSV");
  auto export_args = std::make_shared<PrepArgs>();
  AddCommonOptions(export_command, *export_args);
  export_command->add_option("--format", export_args->format, "h5, fap or csv")
      ->required()
      ->check(CLI::IsMember({"h5", "fap", "csv"}));
  export_command->add_option("--out", export_args->out, "h5: the corpus file; fap/csv: the folder (default SESSION/export)");
  export_command->callback([export_args] {
    prep::PrepOptions options;
    options.export_h5 = export_args->format == "h5";
    options.export_fap = export_args->format == "fap";
    options.export_csv = export_args->format == "csv";
    if (!options.export_h5) {
      options.export_dir = export_args->out;
      PrepArgs folder_args = *export_args;
      folder_args.out.clear();
      return Run(folder_args, options);
    }
    Run(*export_args, options);
  });
}

}  // namespace facecap::cli

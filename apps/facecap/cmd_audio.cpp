// facecap audio import SESSION FILE…: audio recorded on a separate recorder (DAT, field recorder,
// second computer) → which takes lie in which file, written into their take.json "audio_file",
// so `facecap prep` syncs them. The work is prep::ImportAudio; this prints its report.
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "prep/audio_import.h"

namespace facecap::cli {
namespace {

struct ImportArgs {
  std::string session, sync = "auto";
  std::vector<std::string> files;
  bool replace = false, dry_run = false, copy = false, json = false, quiet = false;
  int channel = -1;
  double max_drift_ppm = 200, tolerance_ms = 5;
};

void PrintReport(const prep::AudioImportReport& report) {
  for (const prep::ImportedFile& file : report.files) {
    if (!file.error.empty()) {
      std::printf("%s: error: %s\n", file.source.c_str(), file.error.c_str());
      continue;
    }
    std::printf("%s: %s, %zu capture(s) in 0–%.1f s, %zu take(s) found", file.source.c_str(), prep::ToString(file.mode),
                file.captures.size(), file.duration_s, file.takes.size());
    if (!file.placement.empty())
      std::printf(" → %s (%s%s)", file.audio_file.c_str(), report.dry_run ? "would be: " : "", file.placement.c_str());
    std::printf("\n");
    for (const auto& capture : file.unmatched_captures) std::printf("  no take: %s\n", capture.c_str());
    for (const auto& warning : file.warnings) std::printf("  warning: %s\n", warning.c_str());
  }
  std::printf("%-22s %-10s %-24s %7s %12s  %s\n", "take", "result", "audio_file", "capture", "frame 0 (s)", "note");
  std::map<prep::ImportedTake::Result, int> counts;
  for (const prep::ImportedTake& take : report.takes) {
    ++counts[take.result];
    const bool placed = !take.audio_file.empty();
    std::printf("%-22s %-10s %-24s %7s %12s  %s\n", take.take_id.c_str(), prep::ToString(take.result),
                placed ? take.audio_file.c_str() : "-", placed ? std::to_string(take.capture).c_str() : "-",
                placed ? std::to_string(take.frame0_audio_s).c_str() : "-", take.reason.c_str());
  }
  std::string others;
  for (const auto& [result, count] : counts)
    if (result != prep::ImportedTake::kImported)
      others += (others.empty() ? "" : ", ") + std::to_string(count) + " " + prep::ToString(result);
  std::printf("%s %d of %zu takes%s%s%s\n", report.dry_run ? "dry run: would import" : "imported",
              report.Count(prep::ImportedTake::kImported), report.takes.size(), others.empty() ? "" : " (",
              others.c_str(), others.empty() ? "" : ")");
  if (report.dry_run) std::printf("dry run: nothing was copied, linked or written\n");
  for (const auto& note : report.notes) std::printf("note: %s\n", note.c_str());
}

void Run(const ImportArgs& args) {
  prep::AudioImportOptions options;
  options.channel = args.channel;
  const std::map<std::string, prep::SyncOptions::Mode> modes = {{"auto", prep::SyncOptions::kAuto},
                                                                 {"pulses", prep::SyncOptions::kPulses},
                                                                 {"start-stop", prep::SyncOptions::kStartStop},
                                                                 {"ltc", prep::SyncOptions::kLtc}};
  options.mode = modes.at(args.sync);
  options.max_drift_ppm = args.max_drift_ppm;
  options.tolerance_ms = args.tolerance_ms;
  options.replace = args.replace;
  options.dry_run = args.dry_run;
  options.hard_link = !args.copy;
  std::vector<std::filesystem::path> files(args.files.begin(), args.files.end());
  JobControl job;
  if (!args.quiet && !args.json) job.progress = ProgressPrinter("audio import");
  const prep::AudioImportReport report = prep::ImportAudio(args.session, files, options, job);
  if (!args.quiet && !args.json) EndProgressLine();
  if (args.json)
    PrintJson(report.ToJson());
  else
    PrintReport(report);
  if (report.ok()) return;
  std::string problems;
  for (const auto& file : report.files)
    if (!file.error.empty()) problems += (problems.empty() ? "" : "; ") + file.error;
  if (const int n = report.Count(prep::ImportedTake::kAmbiguous))
    problems += (problems.empty() ? "" : "; ") + std::to_string(n) + " take(s) found in more than one place, left unchanged";
  throw Error("audio import: " + problems);
}

}  // namespace

void AddAudioCommands(CLI::App& app) {
  auto* audio = app.add_subcommand("audio", "Audio recorded apart from the markers");
  audio->require_subcommand(1);
  auto* command = audio->add_subcommand(
      "import", "Find the session's takes in recordings made on a separate recorder (by their sync signal) and set "
                "each take's audio_file; files from outside the session are hard-linked or copied into SESSION/audio/");
  auto args = std::make_shared<ImportArgs>();
  command->add_option("SESSION", args->session, "Session folder")->required()->check(CLI::ExistingDirectory);
  command->add_option("FILE", args->files, "WAV or FLAC recordings, in any order")->required();
  command->add_flag("--replace", args->replace, "Also re-point takes that already have an audio_file");
  command->add_flag("--dry-run", args->dry_run, "Report what would be done; write nothing");
  command->add_flag("--copy", args->copy, "Copy files into SESSION/audio/ even where a hard link would do");
  command->add_option("--channel", args->channel, "Sync channel, 0-based (default: session.json sync_channel)");
  command->add_option("--sync", args->sync, "auto, pulses, start-stop or ltc")
      ->check(CLI::IsMember({"auto", "pulses", "start-stop", "ltc"}))
      ->capture_default_str();
  command->add_option("--max-drift-ppm", args->max_drift_ppm, "Largest recorder clock drift allowed")->capture_default_str();
  command->add_option("--tolerance-ms", args->tolerance_ms, "Allowed on every capture time difference besides the drift")
      ->capture_default_str();
  command->add_flag("--json", args->json, "Print the report as JSON");
  command->add_flag("--quiet", args->quiet, "No progress bar");
  command->callback([args] { Run(*args); });
}

}  // namespace facecap::cli

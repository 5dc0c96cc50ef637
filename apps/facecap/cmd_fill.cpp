// facecap fill IN OUT: fills the gaps of any marker file facecap reads (C3D, QTM TSV, TRC, Motive
// CSV) with the gap filler of prep (prep/gap_fill.h), writes the filled take in OUT's format, the
// per-sample flags beside it (OUT.flags.json: which samples are filled; no marker format but ours
// can say so) and, with --report, what happened to every gap.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "apps/facecap/cli_common.h"
#include "apps/facecap/gap_fill_flags.h"
#include "core/error.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/io/json_text.h"
#include "core/io/output_paths.h"
#include "core/io/registry.h"
#include "core/take_info.h"
#include "prep/pipeline_options.h"

namespace facecap::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFlagsFormat = "facecap-sample-flags";

std::string Mm(double value) {
  if (!std::isfinite(value)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.3f", value);
  return text;
}

fs::path FlagsPathFor(const fs::path& markers) { return markers.string() + ".flags.json"; }

// The side file: the take's non-measured flag runs (core/take_info.h FlagRunsOf), by marker name.
nlohmann::json FlagsJson(const core::Take& take, const fs::path& markers_file) {
  nlohmann::json runs = nlohmann::json::array();
  for (const core::FlagRun& run : core::FlagRunsOf(take))
    runs.push_back({{"marker", run.marker}, {"first", run.first}, {"frames", run.frames}, {"flags", run.flags}});
  return {{"format", kFlagsFormat},
          {"version", 1},
          {"markers_file", markers_file.filename().string()},
          {"frames", take.frame_count()},
          {"rate_hz", take.rate_hz},
          {"flag_bits", {{"measured", core::kMeasured}, {"filled", core::kFilled}, {"edited", core::kEdited},
                         {"invalid", core::kInvalid}}},
          {"runs", std::move(runs)}};
}

// An input that is itself an earlier fill's output keeps its flags: IN.flags.json is applied.
std::int64_t ApplyInputFlags(const fs::path& input, core::Take& take) {
  const fs::path path = FlagsPathFor(input);
  if (!fs::exists(path)) return 0;
  const nlohmann::json json = io::ParseJson(io::ReadFileBytes(path), path.string());
  if (!json.is_object() || json.value("format", "") != kFlagsFormat || !json.contains("runs") || !json["runs"].is_array())
    throw FormatError::AtByte(path.string(), 0, std::string("a \"") + kFlagsFormat + "\" object with \"runs\"");
  std::vector<core::FlagRun> runs;
  for (const auto& run : json["runs"]) {
    if (!run.is_object() || !run.contains("marker") || !run["marker"].is_string() || !run.contains("first") ||
        !run["first"].is_number_integer() || !run.contains("frames") || !run["frames"].is_number_integer() ||
        !run.contains("flags") || !run["flags"].is_number_unsigned() || run["flags"].get<unsigned>() > 255)
      throw FormatError::AtByte(path.string(), 0, "runs of {marker, first, frames, flags (0-255)}");
    runs.push_back({run["marker"].get<std::string>(), run["first"].get<std::int64_t>(), run["frames"].get<std::int64_t>(),
                    static_cast<std::uint8_t>(run["flags"].get<unsigned>())});
  }
  return core::ApplyFlagRuns(runs, take);
}

struct FillArgs {
  std::string input, output, report;
  bool force = false, quiet = false;
  GapFillFlags gap_fill;
};

void RunFill(const FillArgs& args) {
  prep::GapFillOptions options = GapFillOptionsFrom(args.gap_fill);
  if (options.threads == 1) options.threads = 0;  // one take: its gaps on every core
  const fs::path in = args.input, out = args.output, flags_path = FlagsPathFor(out);
  // Every output checked before any work (core/io/output_paths.h).
  io::CheckOutputFile(out, {"OUT", {in}, args.force});
  io::CheckOutputFile(flags_path, {"OUT.flags.json", {in, FlagsPathFor(in)}, args.force});
  if (!args.report.empty()) io::CheckOutputFile(args.report, {"--report", {in}, args.force});
  const io::FormatInfo& out_format = io::FormatForWriting(out, io::DataKind::kMarkers);

  core::Take take = io::ReadTake(in);
  ApplyInputFlags(in, take);
  prep::GapFillSummary summary;
  try {
    summary = prep::FillTakeGaps(take, options, in.filename().string());
  } catch (const OptionsError& error) {
    throw OptionsError(NameGapFillFlag(error.what()));
  }
  if (out_format.id == "c3d")
    io::WriteC3d(take, out);
  else
    io::WriteTake(take, out);
  io::WriteFileAtomically(flags_path, FlagsJson(take, out).dump(1) + "\n");

  if (!args.report.empty()) {
    nlohmann::json gaps = nlohmann::json::array();
    for (const auto& gap : summary.reports) gaps.push_back(prep::ToJson(gap));
    const nlohmann::json report = {
        {"input", in.string()},
        {"output", out.string()},
        {"flags_file", flags_path.string()},
        {"options", prep::GapFillOptionTable().ToJson(options)},
        {"summary",
         {{"gaps", summary.gaps}, {"gaps_filled", summary.gaps_filled}, {"filled_samples", summary.filled_samples},
          {"filled_by_pchip", summary.filled_by_pchip}, {"filled_by_pca", summary.filled_by_pca},
          {"filled_by_rigid", summary.filled_by_rigid}, {"filled_by_pattern", summary.filled_by_pattern},
          {"left_missing", summary.left_missing}, {"fallbacks", summary.correlation_fallbacks}}},
        {"gaps", std::move(gaps)}};
    io::WriteFileAtomically(args.report, report.dump(2) + "\n");
  }
  if (!args.quiet) {
    // One line per gap while that stays readable; the report has them all.
    constexpr std::size_t kListed = 40;
    for (std::size_t i = 0; i < summary.reports.size() && i < kListed; ++i) {
      const prep::GapReport& r = summary.reports[i];
      const std::string validation = r.validation_gaps == 0
                                         ? std::string("not validated")
                                         : "validation " + Mm(r.validation_rmse_mm) + " mm (pchip " +
                                               Mm(r.pchip_validation_rmse_mm) + " mm)";
      if (r.filled)
        std::printf("%-20s frame %7lld  %5lld frames  %-7s %s%s%s\n", r.marker.c_str(), static_cast<long long>(r.first),
                    static_cast<long long>(r.frames), r.method.c_str(), validation.c_str(), r.reason.empty() ? "" : "; ",
                    r.reason.c_str());
      else
        std::printf("%-20s frame %7lld  %5lld frames  not filled: %s\n", r.marker.c_str(), static_cast<long long>(r.first),
                    static_cast<long long>(r.frames), r.reason.c_str());
    }
    if (summary.reports.size() > kListed)
      std::printf("… and %zu more gaps (all in --report)\n", summary.reports.size() - kListed);
  }
  std::printf("%s: %d gaps, %d filled (%lld samples: pchip %lld, pca %lld, rigid %lld, pattern %lld), %lld samples left "
              "missing → %s (+ %s)\n",
              in.c_str(), summary.gaps, summary.gaps_filled, static_cast<long long>(summary.filled_samples),
              static_cast<long long>(summary.filled_by_pchip), static_cast<long long>(summary.filled_by_pca),
              static_cast<long long>(summary.filled_by_rigid), static_cast<long long>(summary.filled_by_pattern),
              static_cast<long long>(summary.left_missing), out.c_str(), flags_path.filename().c_str());
}

}  // namespace

void AddFillCommand(CLI::App& app) {
  auto* command = app.add_subcommand(
      "fill", "Fill the gaps of a marker file (C3D, TSV, TRC, Motive CSV), each by the method that predicts it best");
  auto args = std::make_shared<FillArgs>();
  command->add_option("IN", args->input, "Marker file (format detected from content)")->required()->check(CLI::ExistingFile);
  command->add_option("OUT", args->output, "Filled take (.c3d .tsv .trc); its flags go to OUT.flags.json")->required();
  AddGapFillFlags(command, args->gap_fill);
  command->add_option("--report", args->report, "Write every gap's method and validation error as JSON");
  command->add_flag("--quiet", args->quiet, "Only the summary line");
  AddForceFlag(command, args->force);
  command->callback([args] { RunFill(*args); });
}

}  // namespace facecap::cli

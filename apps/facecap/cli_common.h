#pragma once
// Shared bits of the `facecap` subcommands: registration signatures and output helpers.
#include <filesystem>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/progress.h"

namespace facecap::cli {

// Each subcommand lives in its own cmd_<name>.cpp and registers itself on the app.
void AddInfoCommand(CLI::App& app);
void AddDumpCommand(CLI::App& app);
void AddConvertCommand(CLI::App& app);
void AddFillCommand(CLI::App& app);         // fill (gap filling of any marker file)
void AddFormatsCommand(CLI::App& app);
void AddDemoCommand(CLI::App& app);
void AddSimulateCommand(CLI::App& app);
void AddAcquisitionCommands(CLI::App& app);  // tracker-sim, devices
void AddRecordCommands(CLI::App& app);       // record, takes, recover
void AddPrepCommands(CLI::App& app);         // prep, export
void AddAudioCommands(CLI::App& app);        // audio import
void AddTrainCommand(CLI::App& app);
void AddSynthCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddViewCommand(CLI::App& app);
void AddFaceCommands(CLI::App& app);       // face prepare
void AddRenderCommand(CLI::App& app);      // render (built with FACECAP_BUILD_RENDER)
void AddExperimentCommands(CLI::App& app);  // experiment make (with the renderer), experiment analyse
void AddOptionsCommand(CLI::App& app);      // options (the option tables: docs/options.md)

// `facecap info` as JSON for any supported file (also used by the demo).
nlohmann::json DescribeFile(const std::filesystem::path& path);
// The same facts as aligned "key: value" lines for people.
std::string FormatDescription(const nlohmann::json& description);

// A progress callback that redraws one status line on stderr ("simulate  42% write takes").
std::function<void(const ProgressEvent&)> ProgressPrinter(std::string job_name);
// Ends the redrawn progress line (terminal only).
void EndProgressLine();

// `--force`, described once for every command that writes outputs: an existing output is replaced
// only with it; inputs and a session's recorded data never are (core/io/output_paths.h).
CLI::Option* AddForceFlag(CLI::App* command, bool& force);

// Prints JSON with two-space indentation and a newline.
void PrintJson(const nlohmann::json& json);

}  // namespace facecap::cli

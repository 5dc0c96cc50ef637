// facecap: one binary whose subcommands are thin layers over the libraries.
#include <cstdio>

#include <CLI/CLI.hpp>

#include "apps/facecap/cli_common.h"
#include "core/error.h"
#include "core/log.h"

int main(int argc, char** argv) {
  CLI::App app{"facecap: record, clean, label and prepare facial motion-capture corpora, and train and run "
               "expressive visual-speech models on them."};
  app.set_version_flag("--version", std::string("facecap ") + FACECAP_VERSION);
  app.require_subcommand(1);
  std::string log_level = "warn";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")->capture_default_str();
  app.parse_complete_callback([&] {
    if (!facecap::SetLogLevel(log_level))
      throw CLI::ValidationError("--log-level", "unknown level \"" + log_level + "\"");
  });

  facecap::cli::AddInfoCommand(app);
  facecap::cli::AddDumpCommand(app);
  facecap::cli::AddConvertCommand(app);
  facecap::cli::AddFillCommand(app);
  facecap::cli::AddFormatsCommand(app);
  facecap::cli::AddDemoCommand(app);
  facecap::cli::AddSimulateCommand(app);
  facecap::cli::AddAcquisitionCommands(app);
  facecap::cli::AddRecordCommands(app);
  facecap::cli::AddPrepCommands(app);
  facecap::cli::AddAudioCommands(app);
  facecap::cli::AddTrainCommand(app);
  facecap::cli::AddSynthCommand(app);
  facecap::cli::AddEvalCommand(app);
  facecap::cli::AddViewCommand(app);
  facecap::cli::AddFaceCommands(app);
#ifdef FACECAP_HAVE_RENDER
  facecap::cli::AddRenderCommand(app);
#endif
  facecap::cli::AddExperimentCommands(app);
  facecap::cli::AddOptionsCommand(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    // Help and --version exit 0; every usage error exits 1 like any other user error (CLI11's own
    // codes, 100 and up, would read as crashes to scripts).
    return app.exit(error) == 0 ? 0 : 1;
  } catch (const facecap::Error& error) {
    std::fprintf(stderr, "facecap: error: %s\n", error.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "facecap: error: out of memory\n");
    return 1;
  } catch (const std::exception& error) {
    // Not a facecap::Error: a bug. Say so rather than pretend it was the user's input.
    std::fprintf(stderr, "facecap: internal error: %s (please report it)\n", error.what());
    return 2;
  }
  return 0;
}

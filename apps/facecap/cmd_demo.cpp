// facecap demo: placeholder until the demo take generator lands.
#include "apps/facecap/cli_common.h"
namespace facecap::cli {
void AddDemoCommand(CLI::App& app) { app.add_subcommand("demo", "Run the demo"); }
}  // namespace facecap::cli

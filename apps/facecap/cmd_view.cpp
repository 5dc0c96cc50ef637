// facecap view FILE|SESSION [studio options…]: opens facecap-studio on a take file (.c3d .trc .tsv)
// or a session folder. The CLI does not link Qt (ARCHITECTURE.md: apps/facecap depends on
// everything but viewer), so it replaces itself (execv) with the facecap-studio binary built next
// to it, passing the path and every other argument on; the studio's exit status is the command's.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/facecap/cli_common.h"
#include "core/error.h"

namespace facecap::cli {
namespace {

namespace fs = std::filesystem;

fs::path StudioBinary() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (error) throw IoError("view: cannot find the facecap binary's folder (/proc/self/exe: " + error.message() + ")");
  return self.parent_path() / "facecap-studio";
}

void Run(const std::vector<std::string>& args) {
  if (args.empty() || args.front().empty() || args.front()[0] == '-')
    throw Error("view: give a take file (.c3d, .trc, .tsv) or a session folder first: facecap view FILE|SESSION [options]");
  const fs::path target = args.front();
  if (!fs::exists(target)) throw IoError("view: " + target.string() + " does not exist");
  const fs::path studio = StudioBinary();
  if (access(studio.c_str(), X_OK) != 0)
    throw Error("view: facecap-studio was not built (no " + studio.string() +
                "); build with -DFACECAP_BUILD_VIEWER=ON (needs Qt6 and VTK) to use facecap view");
  std::vector<std::string> storage = {studio.string()};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& arg : storage) argv.push_back(arg.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  execv(studio.c_str(), argv.data());
  throw IoError("view: cannot start " + studio.string() + ": " + std::strerror(errno));
}

}  // namespace

void AddViewCommand(CLI::App& app) {
  auto* command = app.add_subcommand(
      "view", "Open facecap-studio on a take file or a session folder: facecap view FILE|SESSION [--take ID] "
              "[--frame N] [--panel NAME] [--screenshot FILE] … (the studio's own options, see facecap-studio --help)");
  // Everything after `view` (the path and the studio's options) is passed on unparsed.
  command->prefix_command();
  command->callback([command] { Run(command->remaining()); });
}

}  // namespace facecap::cli

// facecap formats: the registry's formats with their extensions.
#include <cstdio>

#include "apps/facecap/cli_common.h"
#include "core/io/registry.h"

namespace facecap::cli {

void AddFormatsCommand(CLI::App& app) {
  auto* command = app.add_subcommand("formats", "List the file formats facecap reads and writes");
  command->callback([] {
    for (const auto& format : io::Formats()) {
      std::string extensions;
      for (auto extension : format.extensions) extensions += std::string(extension) + " ";
      std::printf("%-13s %-8s %-22s %s\n", std::string(format.id).c_str(), io::ToString(format.kind),
                  extensions.c_str(), std::string(format.description).c_str());
    }
  });
}

}  // namespace facecap::cli

#include "apps/facecap/option_flags.h"

namespace facecap::cli {

void OptionFlags::AddConfig(CLI::App* command, const std::string& what) {
  command->add_option("--config", config_,
                      "JSON file of " + what + " options by their config names, nested or dotted (docs/options.md); "
                      "flags given on the command line override it")
      ->check(CLI::ExistingFile);
}

const char* OptionFlags::TypeName(core::OptionKind kind) {
  switch (kind) {
    case core::OptionKind::kInt: return "INT";
    case core::OptionKind::kDouble: return "NUMBER";
    case core::OptionKind::kEnum: return "NAME";
    case core::OptionKind::kList: return "LIST";
    default: return "TEXT";
  }
}

}  // namespace facecap::cli

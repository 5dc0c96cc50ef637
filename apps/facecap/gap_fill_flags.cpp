#include "apps/facecap/gap_fill_flags.h"

#include "prep/pipeline_options.h"

namespace facecap::cli {

void AddGapFillFlags(CLI::App* command, GapFillFlags& flags) {
  flags.flags.Add(command, prep::GapFillOptionTable(), "Gap filling");
  flags.flags.AddConfig(command, "gap filling");
}

std::string NameGapFillFlag(const std::string& message) {
  return OptionFlags::NameFlag(prep::GapFillOptionTable(), message);
}

prep::GapFillOptions GapFillOptionsFrom(const GapFillFlags& flags) {
  return flags.flags.Resolve(prep::GapFillOptionTable(), prep::GapFillOptions{});
}

}  // namespace facecap::cli

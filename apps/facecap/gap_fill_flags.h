#pragma once
// The gap filler's options as command-line flags for `facecap fill`: the rows of
// prep::GapFillOptionTable() (prep/pipeline_options.h), which `facecap prep` / `facecap export`
// offer under the same flag names through prep's table.
#include <string>

#include <CLI/CLI.hpp>

#include "apps/facecap/option_flags.h"
#include "prep/gap_fill.h"

namespace facecap::cli {

struct GapFillFlags {
  OptionFlags flags;
};

// --max-gap, --pchip-max-gap, --method, --markers, --donors, --pca-variance, --pca-components,
// --validation-gaps, --window, --pca-min-frames and --config FILE, bound to `flags`.
void AddGapFillFlags(CLI::App* command, GapFillFlags& flags);
// The options the flags (over the config file) give, checked: a rule broken throws OptionsError
// naming the flag first ("--max-gap: gap_fill.max_gap_s = -1 must be >= 0").
prep::GapFillOptions GapFillOptionsFrom(const GapFillFlags& flags);
// Prefixes an OptionsError of the gap filler with the flag that sets the field it names.
std::string NameGapFillFlag(const std::string& message);

}  // namespace facecap::cli

#pragma once
// The gap filler's options as command-line flags, described once for `facecap fill` and
// `facecap prep` / `facecap export` (the same names in both).
#include <string>

#include <CLI/CLI.hpp>

#include "prep/gap_fill.h"

namespace facecap::cli {

struct GapFillFlags {
  prep::GapFillOptions options;
  std::string method = "auto";
};

// --max-gap, --pchip-max-gap, --method, --markers, --donors, --pca-variance, --pca-components,
// --validation-gaps, --window, bound to `flags`.
void AddGapFillFlags(CLI::App* command, GapFillFlags& flags);
// The options the flags give, checked: a rule broken throws OptionsError naming the flag first
// ("--max-gap: gap_fill.max_gap_s = -1 must be >= 0").
prep::GapFillOptions GapFillOptionsFrom(const GapFillFlags& flags);
// Prefixes an OptionsError of the gap filler with the flag that sets the field it names.
std::string NameGapFillFlag(const std::string& message);

}  // namespace facecap::cli

#pragma once
// The one description of prep's options (core/option_table.h): every field of PrepOptions a user
// tunes, each stage's under its name ("gap_fill.max_gap_s", "head_frame.bone_tolerance_mm"), with
// the flag `facecap prep` / `facecap export` give it, help, unit and range. docs/options.md lists
// them. A field that is deliberately not a row is named in tests/core/option_table_test.cpp's
// field-count check with the reason.
#include "core/option_table.h"
#include "prep/gap_fill.h"
#include "prep/pipeline.h"

namespace facecap::prep {

// The gap filler's options, the same flags for `facecap fill` and `facecap prep`. Without
// `threads` (prep fills one take's gaps on one thread, its takes already run side by side;
// `facecap fill` uses every core).
const core::OptionTable<GapFillOptions>& GapFillOptionTable();

// Every prep option; the gap filler's rows are GapFillOptionTable()'s under "gap_fill.".
const core::OptionTable<PrepOptions>& PrepOptionTable();

}  // namespace facecap::prep

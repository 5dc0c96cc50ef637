#pragma once
// The one description of the trainer's options (core/option_table.h): `facecap train`'s flags and
// `--config FILE`, the train report's "options" and the studio's training form come from it
// (docs/options.md). Not rows: fit.threads (each (emotion, component) fit is single-threaded so
// models do not depend on the thread count; `threads` spreads the fits instead).
#include "core/option_table.h"
#include "training/trainer.h"

namespace facecap::train {

const core::OptionTable<TrainOptions>& TrainOptionTable();

}  // namespace facecap::train

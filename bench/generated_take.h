#pragma once
// The benchmark workload of issue 2: a generated one-hour take, 100 markers at 200 Hz with 8 analog
// channels at 2 kHz, smooth trajectories with a few gaps (so missing-marker paths are exercised).
// Deterministic: the same take every run.
#include <cstdint>

#include "core/take.h"

namespace facecap::bench {

struct GeneratedTakeSpec {
  int markers = 100;
  double rate_hz = 200.0;
  double seconds = 3600.0;
  int analog_channels = 8;
  double analog_rate_hz = 2000.0;
  double missing_fraction = 0.01;  // share of marker samples in gaps
};

core::Take GenerateTake(const GeneratedTakeSpec& spec = {});

}  // namespace facecap::bench

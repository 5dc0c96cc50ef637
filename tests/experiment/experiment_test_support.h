#pragma once
// A hand-made experiment folder for the experiment and listener-window tests: design.json with
// `sentences` × `emotions` stimuli and the listeners' seeded orders (experiment::MakeExperiment's
// layout, without synthesis or rendering), optionally with tiny grey videos a player can decode.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "experiment/experiment_design.h"

namespace facecap::test {

struct SyntheticExperimentOptions {
  int sentences = 3;
  std::vector<std::string> emotions = {"happy", "angry", "sad", "neutral"};
  int listeners = 2;
  int repetitions = 1;
  bool replay_allowed = true;
  std::uint64_t seed = 1;
  std::int64_t frames = 8;  // per stimulus, at 25 fps
};

// Writes EXP/design.json and EXP/orders/*.csv; objective labels: the emotion itself, except
// every stimulus of the first sentence is labelled with the next emotion (a known confusion).
experiment::Experiment WriteSyntheticExperiment(const std::filesystem::path& exp, const SyntheticExperimentOptions& options);

}  // namespace facecap::test

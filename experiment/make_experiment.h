#pragma once
// `facecap experiment make`: the stimuli of a perceptual test and everything a listener session
// and the analysis need, in one folder (docs/experiment.md):
//   EXP/design.json            the design, the stimuli, the listeners, the objective labels
//   EXP/stimuli/<id>.mp4       each sentence synthesised in each emotion, with the neutral audio
//   EXP/stimuli/<id>.fap       the FAP stream the video plays
//   EXP/audio/<sentence>.wav   the sentence's neutral speech (mono), shared by its stimuli
//   EXP/orders/<listener>.csv  the listener's seeded, balanced order
//   EXP/answers/               filled by listener sessions
// Needs an X display (the face is drawn with VTK offscreen; xvfb-run on a server).
#include <filesystem>

#include "core/progress.h"
#include "experiment/experiment_design.h"

namespace facecap::experiment {

// Checks the design and every input (models, corpus, session audio, the face) before writing;
// design.json is written last, so a folder without one is not an experiment. Refuses (Error) a
// folder whose answers/ already holds answers, whatever the caller's overwrite rule allowed:
// listeners' answers are never replaced. `face_dir` empty: the shipped face. Throws Error naming
// the missing model (and the models the folder has), what SentenceFromCorpus/Text throw, what
// rendering throws, CancelledError when `control` asks.
Experiment MakeExperiment(const ExperimentDesign& design, const std::filesystem::path& exp,
                          const std::filesystem::path& face_dir = {}, const JobControl& control = {});

}  // namespace facecap::experiment

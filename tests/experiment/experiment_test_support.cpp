#include "tests/experiment/experiment_test_support.h"

#include <algorithm>

#include "experiment/trial_order.h"

namespace facecap::test {

experiment::Experiment WriteSyntheticExperiment(const std::filesystem::path& exp, const SyntheticExperimentOptions& options) {
  experiment::Experiment e;
  auto& d = e.design;
  d.models_dir = "models";
  d.emotions = options.emotions;
  d.listeners = options.listeners;
  d.repetitions = options.repetitions;
  d.replay_allowed = options.replay_allowed;
  d.seed = options.seed;
  d.width = 64;
  d.height = 48;
  e.created_utc = "2026-01-01T00:00:00Z";
  experiment::ObjectiveLabels objective;
  objective.classifier = "test labels";
  objective.classes = d.answers;
  for (int s = 0; s < options.sentences; ++s) {
    const std::string sentence = "s00" + std::to_string(s + 1);
    d.sentences.push_back(sentence);
    e.sentences.push_back({sentence, "text " + sentence, "hand-made", "hand-made"});
    for (std::size_t k = 0; k < d.emotions.size(); ++k) {
      experiment::Stimulus stimulus;
      stimulus.id = sentence + "-" + d.emotions[k];
      stimulus.sentence = sentence;
      stimulus.text = "text " + sentence;
      stimulus.emotion = d.emotions[k];
      stimulus.video = "stimuli/" + stimulus.id + ".mp4";
      stimulus.fap = "stimuli/" + stimulus.id + ".fap";
      stimulus.audio = "audio/" + sentence + ".wav";
      stimulus.frames = options.frames;
      stimulus.fps = 25.0;
      e.stimuli.push_back(stimulus);
      objective.predicted.push_back(s == 0 ? d.emotions[(k + 1) % d.emotions.size()] : d.emotions[k]);
    }
  }
  e.objective = objective;
  std::vector<int> emotion_of;
  for (const auto& s : e.stimuli)
    emotion_of.push_back(static_cast<int>(std::find(d.emotions.begin(), d.emotions.end(), s.emotion) - d.emotions.begin()));
  for (int l = 0; l < d.listeners; ++l) {
    const std::string id = experiment::ListenerId(l + 1, d.listeners);
    std::vector<std::string> ids;
    for (int i : experiment::BalancedOrder(emotion_of, d.repetitions, experiment::ListenerSeed(d.seed, l)))
      ids.push_back(e.stimuli[static_cast<std::size_t>(i)].id);
    experiment::WriteOrder(experiment::OrderPath(exp, id), ids);
    e.listener_ids.push_back(id);
  }
  std::filesystem::create_directories(exp);
  experiment::SaveExperiment(e, exp);
  return e;
}

}  // namespace facecap::test

#include "experiment/analysis.h"

#include <algorithm>
#include <cstdio>

#include "core/error.h"
#include "experiment/answers.h"
#include "experiment/experiment_design.h"
#include "experiment/trial_order.h"

namespace facecap::experiment {
namespace fs = std::filesystem;

namespace {

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t mid = values.size() / 2;
  return values.size() % 2 == 1 ? values[mid] : 0.5 * (values[mid - 1] + values[mid]);
}

}  // namespace

ExperimentAnalysis AnalyseExperiment(const fs::path& exp) {
  const Experiment experiment = LoadExperiment(exp);
  const auto& design = experiment.design;
  std::vector<std::string> stimulus_ids;
  for (const auto& s : experiment.stimuli) stimulus_ids.push_back(s.id);

  ExperimentAnalysis analysis;
  analysis.exp = exp;
  std::vector<fs::path> files;
  if (fs::is_directory(AnswersDir(exp)))
    for (const auto& entry : fs::directory_iterator(AnswersDir(exp)))
      if (entry.is_regular_file() && entry.path().extension() == ".csv") files.push_back(entry.path());
  std::sort(files.begin(), files.end());

  std::vector<std::string> truth, chosen;
  for (const fs::path& file : files) {
    const std::string listener = file.stem().string();
    const std::string source = file.string();
    const std::vector<Answer> answers = ReadAnswers(file);
    const fs::path order_path = OrderPath(exp, listener);
    if (!fs::exists(order_path))
      throw FormatError(source, {}, "answers of a listener of this experiment (no " + order_path.string() + ")");
    const std::vector<std::string> order = ReadOrder(order_path, stimulus_ids);
    if (answers.size() > order.size())
      throw FormatError(source, {}, "at most " + std::to_string(order.size()) + " answers (the listener's order), found " +
                                        std::to_string(answers.size()));
    ListenerSummary summary;
    summary.id = listener;
    summary.trials = static_cast<int>(order.size());
    std::vector<double> times;
    for (const Answer& a : answers) {
      auto fail = [&](const std::string& expected) {
        throw FormatError(source, {}, "trial " + std::to_string(a.trial) + ": " + expected);
      };
      if (a.listener != listener) fail("listener \"" + listener + "\" (the file's name), not \"" + a.listener + "\"");
      const std::string& expected_stimulus = order[static_cast<std::size_t>(a.trial - 1)];
      if (a.stimulus != expected_stimulus)
        fail("stimulus " + expected_stimulus + " (orders/" + listener + ".csv), not \"" + a.stimulus + "\"");
      const Stimulus* stimulus = experiment.FindStimulus(a.stimulus);
      if (a.emotion != stimulus->emotion) fail("emotion " + stimulus->emotion + " (the stimulus's), not \"" + a.emotion + "\"");
      if (std::find(design.answers.begin(), design.answers.end(), a.answer) == design.answers.end())
        fail("an answer category of the design, not \"" + a.answer + "\"");
      truth.push_back(a.emotion);
      chosen.push_back(a.answer);
      times.push_back(a.response_time_s);
      summary.replays += a.replays;
    }
    summary.answered = static_cast<int>(answers.size());
    summary.median_response_s = Median(times);
    analysis.listeners.push_back(summary);
  }
  if (truth.empty())
    throw Error("experiment " + exp.string() + " has no answers yet (" + AnswersDir(exp).string() +
                "/<listener>.csv, written by facecap-listen)");
  analysis.listening = train::MakeRecognitionTable(truth, chosen, design.emotions, design.answers);

  if (experiment.objective) {
    std::vector<std::string> emotions;
    for (const auto& s : experiment.stimuli) emotions.push_back(s.emotion);
    analysis.objective = train::MakeRecognitionTable(emotions, experiment.objective->predicted, design.emotions,
                                              experiment.objective->classes);
    analysis.objective_classifier = experiment.objective->classifier;
  } else {
    analysis.objective_note = experiment.objective_note.empty() ? "no objective labels in design.json" : experiment.objective_note;
  }
  return analysis;
}

nlohmann::json AnalysisToJson(const ExperimentAnalysis& analysis) {
  nlohmann::json listeners = nlohmann::json::array();
  for (const auto& l : analysis.listeners)
    listeners.push_back({{"id", l.id}, {"answered", l.answered}, {"trials", l.trials},
                         {"median_response_s", l.median_response_s}, {"replays", l.replays}});
  nlohmann::json root = {{"format", "facecap-experiment-analysis"}, {"version", 1},
                         {"experiment", analysis.exp.string()}, {"listeners", listeners},
                         {"listening", train::TableToJson(analysis.listening)}};
  if (analysis.objective) {
    root["objective"] = train::TableToJson(*analysis.objective);
    root["objective"]["classifier"] = analysis.objective_classifier;
  } else {
    root["objective"] = nullptr;
    root["objective_note"] = analysis.objective_note;
  }
  return root;
}

std::string FormatAnalysis(const ExperimentAnalysis& analysis) {
  std::string text;
  char line[200];
  for (const auto& l : analysis.listeners) {
    std::snprintf(line, sizeof line, "listener %-6s %3d of %3d trials answered, median response %.2f s, %d replays\n",
                  l.id.c_str(), l.answered, l.trials, l.median_response_s, l.replays);
    text += line;
  }
  text += "\n" + train::FormatTable(analysis.listening, "Listeners (rows: emotion shown, columns: answer chosen)");
  if (analysis.objective)
    text += "\n" + train::FormatTable(*analysis.objective, "Objective classifier on the stimuli's FAP streams (" +
                                                         analysis.objective_classifier + ")");
  else
    text += "\nObjective classifier: " + analysis.objective_note + "\n";
  return text;
}

}  // namespace facecap::experiment

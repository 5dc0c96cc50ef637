#pragma once
// `facecap experiment analyse EXP`: every listener's answers (EXP/answers/*.csv) checked against
// the design and the listener's order, pooled into one recognition table; and the same table for
// the objective classifier's labels of the same stimuli (design.json "objective").
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "training/recognition_table.h"

namespace facecap::experiment {

struct ListenerSummary {
  std::string id;
  int answered = 0, trials = 0;     // trials = the length of the listener's order
  double median_response_s = 0.0;   // 0 without answers
  int replays = 0;
};

struct ExperimentAnalysis {
  std::filesystem::path exp;
  std::vector<ListenerSummary> listeners;  // those with an answers file, sorted by id
  train::RecognitionTable listening;             // every answer of every listener
  std::optional<train::RecognitionTable> objective;
  std::string objective_classifier;
  std::string objective_note;              // why there is no objective table
};

// Throws what LoadExperiment throws; FormatError naming the answers file and the trial for an
// answer whose listener is not the file's, whose stimulus is not the order's at that trial (or
// not in the design), whose emotion is not the stimulus's, or whose answer is not a category;
// Error when no listener has answered yet.
ExperimentAnalysis AnalyseExperiment(const std::filesystem::path& exp);

nlohmann::json AnalysisToJson(const ExperimentAnalysis& analysis);
std::string FormatAnalysis(const ExperimentAnalysis& analysis);

}  // namespace facecap::experiment

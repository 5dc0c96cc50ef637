#pragma once
// The statistics of a forced-choice test (docs/experiment.md, "Statistics"): a confusion matrix
// (rows: the stimuli's emotions, columns: the answer categories), the recognition rate per
// emotion with a Wilson 95 % interval, and a one-sided exact binomial test against chance
// (1 / number of categories): the probability of at least that many right answers by guessing.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace facecap::train {

struct ConfidenceInterval {
  double low = 0.0, high = 0.0;
};

// Wilson score interval for `successes` of `trials` at normal quantile z (1.96 for 95 %).
// Trials = 0 gives [0, 1]. Throws Error for successes outside [0, trials].
ConfidenceInterval WilsonInterval(std::int64_t successes, std::int64_t trials, double z = 1.959963984540054);

// P(X >= k) for X ~ Binomial(n, p), summed exactly in log space. Throws Error for k or n
// negative, k > n, or p outside [0, 1].
double BinomialUpperTail(std::int64_t k, std::int64_t n, double p);

struct RecognitionRow {
  std::string emotion;
  std::int64_t trials = 0, correct = 0;
  double rate = 0.0;          // correct / trials (0 without trials)
  ConfidenceInterval ci95;
  double p_chance = 1.0;      // P(at least `correct` right by guessing)
  bool answerable = true;     // the emotion is one of the categories (else it can never be right)
};

struct RecognitionTable {
  std::vector<std::string> emotions;    // rows
  std::vector<std::string> categories;  // columns
  std::vector<std::vector<std::int64_t>> counts;  // emotions × categories
  double chance = 0.0;                  // 1 / categories
  std::vector<RecognitionRow> rows;     // one per emotion
  RecognitionRow overall;               // every answer ("all")

  std::int64_t Count(const std::string& emotion, const std::string& category) const;
};

// truth[i] is the stimulus's emotion, chosen[i] the answer. Throws Error for sizes that differ,
// fewer than 2 categories, a truth not in `emotions` or an answer not in `categories` (naming it).
RecognitionTable MakeRecognitionTable(const std::vector<std::string>& truth, const std::vector<std::string>& chosen,
                                      const std::vector<std::string>& emotions, const std::vector<std::string>& categories);

nlohmann::json TableToJson(const RecognitionTable& table);
// The confusion matrix and the rates as aligned text for a terminal.
std::string FormatTable(const RecognitionTable& table, const std::string& title);

}  // namespace facecap::train
